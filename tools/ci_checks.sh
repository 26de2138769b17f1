#!/usr/bin/env bash
# The checks CI runs after the README's test command (.ci/run), each of which fails CI on its own:
#   1. format:   clang-format --dry-run -Werror over the tracked C++ files, once .ci/format-enforced exists (the file
#                is added with the repository-wide formatting commit; until then the step says it is skipped);
#   2. sanitize: a clang build with AddressSanitizer + UndefinedBehaviorSanitizer (-O1 -g, asserts on, reports abort:
#                -fno-sanitize-recover=all) in build-asan/, and the tests of the subset below run in it;
#   3. fuzz:     the libFuzzer harnesses of tests/fuzz (built in the same folder), each for a bounded time from a
#                seed corpus made here (never stored in the repository) from ../shared/data, from walkscan's own
#                writers (fuzz_seeds) and from `walkscan scene` / `walkscan model` (build/bin, the README build).
#                A crash, a sanitizer report, a leak, a timeout (-timeout) or running out of memory (-rss_limit_mb)
#                fails the step and leaves the input in build-asan/fuzz-artifacts/.
#
# Time on the 2-core CI machine, measured cold (no ccache): see the stage times printed at the end and the figures in
# the comments of each step. Where the machine keeps its ccache between runs, the sanitizer build of a clean clone is
# cache hits but for its links (-fdebug-prefix-map in sanitize_build). The sanitized test subset is what keeps the
# whole CI under 30 minutes:
#   - label ui is left out (the viewer is not even built here: WALKSCAN_UI=OFF): Xvfb, Chromium and the Vulkan
#     swapchain are third-party code that the sanitizers would only slow down;
#   - label gpu is left out: those tests spend their time inside lavapipe (uninstrumented Mesa), which the sanitizers
#     do not see into, and the Vulkan loader's and Mesa's one-off allocations would read as leaks;
#   - everything else runs, label data included (the readers on real files are where bad memory accesses hide),
#     except the tests listed in ASAN_EXCLUDE below, which run the CPU pipeline on the 7M-point office or the
#     office walk and take minutes each under ASan; the release build runs them.
#
# Environment: WALKSCAN_CI_STEPS (default "format sanitize fuzz") picks steps; WALKSCAN_FUZZ_SECONDS (default 30) is
# each harness's run time; WALKSCAN_DATA (default ../shared/data) is the third-party data.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
STEPS=${WALKSCAN_CI_STEPS:-format sanitize fuzz}
FUZZ_SECONDS=${WALKSCAN_FUZZ_SECONDS:-30}
DATA=${WALKSCAN_DATA:-$ROOT/../shared/data}
ASAN_BUILD=$ROOT/build-asan
JOBS=2
# Tests that the sanitized build does not run (ctest -E regex), with why: see the header above.
# Register.ApproximatePosesOfTheOfficeAreRecovered registers the office's 15 stations at 1.2 M points (58 s of CPU
# in the release build), Register.ApproximatePosesAtLowDensity* at 600 k (51 s, 48 s on seed 21). AuditOffice.* audit
# the model cli.demo builds (its fixture), which this build leaves out. Register.ApproximatePosesAtQuarterDensity...
# registers the stations at 300 k points (34 s), Points/WalkOfficeSmall.* walks office-small scanned at 2 M and 3 M
# points; the same code runs sanitized on the smaller scans of the other register and walk tests.
ASAN_EXCLUDE='^(cli\.demo|DemoReport\.|AuditOffice\.|Register\.ApproximatePoses(OfTheOfficeAreRecovered|AtLowDensityAreRightOrRefused|AtLowDensityOnASecondSeedAreWithinOneCentimetre|AtQuarterDensityAreRightOrRefused)$|Register\.TruePosesAtQuarterDensityKeepEveryStationsHeight$|Points/WalkOfficeSmall\.)'
declare -a TIMES=()
# Also left out, as repeats of sanitized tests: NavGraphData.DungeonLevelsAreConnectedThroughStairsAndRamps models and
# graphs the Recast dungeon scanned at 8 M points (50 s sanitized, 6 s in release); MeshScene.DungeonIsScannedWith...
# and cli.scene.dungeon read and scan the same mesh sanitized, and the model and graph stages run sanitized on every
# preset (NavGraphScenes.*). cli.register.pcl_room registers PCL's two room scans (42 s): cli.model.register_pcl_room
# runs the same registration (runRegisterStage, the same defaults) of the same pair sanitized before its model, and
# cli.register.pcl_room_approximate_refused the same command on them.
ASAN_EXCLUDE+='|^(NavGraphData\.DungeonLevelsAreConnectedThroughStairsAndRamps|cli\.register\.pcl_room)$'

stage() { echo; echo "==== ci: $*"; }
rc=0
timed() { # timed NAME command...: runs the command (errexit on inside), records its wall time; a failure sets rc=1
    local name=$1 t0=$SECONDS status=0
    shift
    set +e
    (set -e; "$@")
    status=$?
    set -e
    LAST_STATUS=$status
    [ $status -eq 0 ] || rc=1
    TIMES+=("$name: $((SECONDS - t0)) s$([ $status -eq 0 ] || echo ", FAILED")")
}
wants() { [[ " $STEPS " == *" $1 "* ]]; }

# ---- 1. format -------------------------------------------------------------------------------------------------
format_check() {
    if [ ! -e .ci/format-enforced ]; then
        echo "format check skipped: .ci/format-enforced is absent (added with the formatting commit)"
        return 0
    fi
    local files
    mapfile -t files < <(git ls-files -- '*.cpp' '*.h' '*.hpp' '*.cc')
    echo "clang-format --dry-run -Werror over ${#files[@]} files ($(clang-format --version))"
    printf '%s\0' "${files[@]}" | xargs -0 -n 50 clang-format --dry-run -Werror
}

# ---- 2. sanitize -----------------------------------------------------------------------------------------------
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

# Only what the steps asked for is built: the test programs the sanitized tests run (target walkscan_cpu_tests: no
# benchmarks, no programs of label gpu or ui or reading cli.demo's output, whose placeholders <program>_NOT_BUILT
# ctest then skips) and the fuzzers.
# -fdebug-prefix-map: with -g, ccache hashes the build folder's absolute path (the debug information holds it) and a
# clean clone elsewhere would miss every object; mapped to ".", a second clone's build is cache hits like the
# release build (CCACHE_BASEDIR makes the other paths relative).
sanitize_build() {
    local launcher=() targets=()
    if command -v ccache >/dev/null; then
        export CCACHE_BASEDIR="$ROOT"
        launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
    fi
    local flags="-O1 -g -fdebug-prefix-map=$ROOT=."
    cmake -S . -B "$ASAN_BUILD" "${launcher[@]}" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="$flags" \
        -DCMAKE_C_FLAGS_DEBUG="$flags" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
        -DWALKSCAN_SANITIZE=address,undefined -DWALKSCAN_FUZZ=ON -DWALKSCAN_UI=OFF ${WALKSCAN_CMAKE_ARGS:-} >/dev/null
    if wants sanitize; then targets+=(walkscan_cpu_tests); fi
    if wants fuzz; then targets+=(fuzzers); fi
    cmake --build "$ASAN_BUILD" -j "$JOBS" --target "${targets[@]}"
}

sanitize_tests() {
    ctest --test-dir "$ASAN_BUILD" --output-on-failure -j "$JOBS" -LE '^(ui|gpu)$' -E "$ASAN_EXCLUDE|_NOT_BUILT\$"
}

# ---- 3. fuzz ---------------------------------------------------------------------------------------------------
FUZZERS=(ply pcd las xyz e57 ptx bvh c3d scene_json model_folder)
SEP=$'\n--walkscan-fuzz-next-file--\n' # tests/fuzz/fuzz_support.h FILE_SEPARATOR

# seed_from FILE DIR [BYTES]: the file into DIR when it is at most BYTES (default 64 KiB), else its first BYTES.
seed_from() {
    local f=$1 dir=$2 max=${3:-65536}
    [ -f "$f" ] || return 0
    head -c "$max" "$f" >"$dir/$(basename "$f")"
}

# A BVH cut to its hierarchy and first frames, with the frame count fixed: a valid file of seed size.
bvh_head() {
    awk -v keep="$3" '
        /^Frames:/ { print "Frames: " keep; next }
        motion && frames >= keep { exit }
        { print }
        /^Frame Time:/ { motion = 1; next }
        motion { frames++ }' "$1" >"$2"
}

make_corpus() {
    local seeds=$ASAN_BUILD/fuzz-seeds tmp=$ASAN_BUILD/fuzz-seeds/work
    rm -rf "$seeds"
    mkdir -p "$tmp"
    for f in "${FUZZERS[@]}"; do mkdir -p "$seeds/$f"; done
    "$ASAN_BUILD/fuzz/fuzz_seeds" "$seeds"
    # The third-party data: small files whole, big ones as prefixes or cut to a few frames.
    if [ -d "$DATA" ]; then
        for f in "$DATA"/scans/pcl_room/*.pcd; do seed_from "$f" "$seeds/pcd" 8192; done
        # E57: the reference files small enough to be seeds whole (a prefix of one lacks its XML, written last).
        for f in "$DATA"/scans/e57/*.e57; do
            if [ "$(stat -c %s "$f")" -le 65536 ]; then cp "$f" "$seeds/e57/"; fi
        done
        local n=0
        for f in "$DATA"/mocap/*/*.bvh; do
            n=$((n + 1))
            [ $n -le 6 ] || break
            bvh_head "$f" "$seeds/bvh/$(basename "$f")" 4
        done
        # C3D: each file's header and parameter section (the first 4 KiB), one with its first frames (32 KiB).
        for f in "$DATA"/gaitlab/*/*.c3d; do head -c 4096 "$f" >"$seeds/c3d/head-$(basename "$f")"; done
        for f in "$DATA"/gaitlab/*/*.c3d; do
            seed_from "$f" "$seeds/c3d" 32768
            break
        done
    else
        echo "fuzz: $DATA is absent; seeds from walkscan's own writers only"
    fi
    cp tests/scenes/data/*.json "$seeds/scene_json/"
    # walkscan's scene tool: every preset's scene file, one small scan, and its model folder with graph.bin.
    local walkscan=$ROOT/build/bin/walkscan
    local presets
    presets=$("$walkscan" scene list | awk 'NF { print $1 }' | grep -E '^[a-z][a-z0-9-]*$' || true)
    for p in $presets; do
        "$walkscan" scene "$p" --points 2000 -o "$tmp/$p.ply" --write-scene "$seeds/scene_json/$p.json" >/dev/null 2>&1
        seed_from "$tmp/$p.ply" "$seeds/ply" 8192 # a prefix: the header with its stations and the first points
    done
    # A scan small enough to be a seed whole (about 50 KB), and its model folder at 0.2 m voxels (about 45 KB).
    "$walkscan" scene narrow --points 1500 --seed 5 -o "$tmp/whole-narrow.ply" >/dev/null 2>&1
    seed_from "$tmp/whole-narrow.ply" "$seeds/ply"
    "$walkscan" model "$tmp/whole-narrow.ply" --voxel 0.2 -o "$tmp/model" >/dev/null 2>&1
    "$walkscan" graph "$tmp/model" >/dev/null 2>&1
    { cat "$tmp/model/model.json"; printf '%s' "$SEP"; cat "$tmp/model/points.ply"; printf '%s' "$SEP"
      cat "$tmp/model/graph.bin"; } >"$seeds/model_folder/narrow"
    rm -rf "$tmp"
    for f in "${FUZZERS[@]}"; do echo "fuzz: $f: $(ls "$seeds/$f" | wc -l) seeds"; done
}

# run_fuzzer NAME: runs one harness for FUZZ_SECONDS on a fresh copy of its seeds; prints its log on failure.
run_fuzzer() {
    local name=$1 corpus=$ASAN_BUILD/fuzz-corpus/$1 log=$ASAN_BUILD/fuzz-logs/$1.log
    rm -rf "$corpus"
    mkdir -p "$corpus" "$ASAN_BUILD/fuzz-logs" "$ASAN_BUILD/fuzz-artifacts"
    if "$ASAN_BUILD/fuzz/fuzz_$name" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
        -max_len=65536 -print_final_stats=1 -artifact_prefix="$ASAN_BUILD/fuzz-artifacts/$name-" \
        "$corpus" "$ASAN_BUILD/fuzz-seeds/$name" >"$log" 2>&1; then
        echo "fuzz: $name: ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs," \
            "$(find "$corpus" -type f | wc -l) corpus files)"
    else
        echo "fuzz: $name: FAILED (log $log, input in $ASAN_BUILD/fuzz-artifacts/)"
        return 1
    fi
}
export -f run_fuzzer
export ASAN_BUILD FUZZ_SECONDS

fuzz_all() {
    # Two harnesses at a time, one per core; every harness runs, and any failure fails the step. The failures'
    # reports follow, one after the other.
    rm -rf "$ASAN_BUILD/fuzz-artifacts"
    local status=0
    printf '%s\n' "${FUZZERS[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_fuzzer {}' || status=1
    for f in "${FUZZERS[@]}"; do
        if ls "$ASAN_BUILD/fuzz-artifacts/$f-"* >/dev/null 2>&1; then
            echo "---- fuzz_$f: the end of its log"
            tail -n 40 "$ASAN_BUILD/fuzz-logs/$f.log"
        fi
    done
    return $status
}

report() {
    stage "stage times"
    printf '  %s\n' "${TIMES[@]}"
    [ $rc -eq 0 ] && echo "ci checks: passed" || echo "ci checks: FAILED"
}
if wants format; then
    stage "format"
    timed format format_check
fi
if wants sanitize || wants fuzz; then
    stage "sanitizer build (build-asan: clang, -fsanitize=address,undefined, libFuzzer coverage)"
    timed "sanitizer build" sanitize_build
    if [ $rc -ne 0 ]; then report; exit 1; fi
fi
if wants sanitize; then
    stage "tests under AddressSanitizer + UndefinedBehaviorSanitizer"
    timed "sanitizer tests" sanitize_tests
fi
if wants fuzz; then
    stage "fuzzing: ${#FUZZERS[@]} harnesses, ${FUZZ_SECONDS} s each"
    timed "fuzz seeds" make_corpus
    if [ $LAST_STATUS -eq 0 ]; then timed "fuzz runs" fuzz_all; fi
fi
report
exit $rc
