#!/usr/bin/env bash
# walkscan batch on the built-in narrow scene: three profiles write three walk folders and a 3-row batch.csv; a
# deleted folder is the only row a re-run walks; a missing model and an unreachable goal are reported with their
# reasons while the other rows run; a malformed manifest exits 2 naming its line.
# usage: test_batch.sh WALKSCAN OUTDIR
set -u
WS=$1
T=$2
rm -rf "$T" && mkdir -p "$T"
cd "$T" || exit 1
fail() { echo "FAIL: $*"; exit 1; }

"$WS" scene narrow -o narrow.ply --seed 3 > scene.log 2>&1 || fail "scene: $(cat scene.log)"

# 1. Three profiles, three walks.
cat > three.csv <<'CSV'
# three profiles on the narrow scene
model,subject,profile,start,goal,stride
narrow.ply,builtin,adult,"2.5,1,0","8.5,1,0",
narrow.ply,builtin,elderly,8.5 1 0,12.5 2.5 0,1.1
narrow.ply,builtin,wheelchair,"8.5,1,0","12.5,2.5,0",
CSV
"$WS" batch three.csv -o out --jobs 2 --density 200 > run1.log 2>&1 || fail "first run: $(cat run1.log)"
cat run1.log
[ "$(ls out/walks | wc -l)" -eq 3 ] || fail "expected 3 walk folders, got: $(ls out/walks)"
for d in 001-builtin-adult 002-builtin-elderly 003-builtin-wheelchair; do
    for f in metrics.json motion.bvh footprints.csv batch_row.json; do
        [ -s "out/walks/$d/$f" ] || fail "out/walks/$d/$f missing"
    done
done
[ "$(tail -n +2 out/batch.csv | wc -l)" -eq 3 ] || fail "batch.csv should have 3 rows: $(cat out/batch.csv)"
[ "$(grep -c ',ok,yes,' out/batch.csv)" -eq 3 ] || fail "all three should reach the goal: $(cat out/batch.csv)"
grep -q "profile adult" out/batch.html && grep -q "profile wheelchair" out/batch.html || fail "batch.html plots"
[ "$(ls out/models | wc -l)" -eq 1 ] || fail "the scan should be modelled once: $(ls out/models)"

# 2. Resumable: delete one walk folder, re-run: only that row walks, the model is reused.
rm -rf out/walks/002-builtin-elderly
touch -d '2000-01-01' out/walks/001-builtin-adult/metrics.json
"$WS" batch three.csv -o out > run2.log 2>&1 || fail "second run: $(cat run2.log)"
cat run2.log
grep -q "3 rows: 1 walked, 2 skipped" run2.log || fail "the re-run should walk only the deleted row"
grep -q "row 2 (002-builtin-elderly): walked" run2.log || fail "row 2 not walked again"
grep -q "row 1 (001-builtin-adult): complete, skipped" run2.log || fail "row 1 not skipped"
grep -q "complete, reused" run2.log || fail "the model was not reused"
[ -s out/walks/002-builtin-elderly/metrics.json ] || fail "row 2's folder not rewritten"
[ "$(date -r out/walks/001-builtin-adult/metrics.json +%Y)" = 2000 ] || fail "row 1's folder was rewritten"
[ "$(tail -n +2 out/batch.csv | wc -l)" -eq 3 ] || fail "batch.csv should still have 3 rows"

# 3. Bad rows: a missing model file and an unreachable goal (a wheelchair through the 0.70 m passage).
cat > bad.csv <<'CSV'
scan,subject,profile,start,goal
missing.ply,builtin,adult,"2.5,1,0","8.5,1,0"
narrow.ply,builtin,wheelchair,"2.5,1,0","8.5,1,0"
narrow.ply,builtin,adult,"8.5,1,0","12.5,2.5,0"
CSV
"$WS" batch bad.csv -o bad --density 200 > run3.log 2>&1 || fail "bad rows should still exit 0: $(cat run3.log)"
cat run3.log
sed -n 2p bad/batch.csv | grep -q ',failed,no,.*model or scan not found: .*missing.ply' ||
    fail "row 1 should fail on the missing file: $(cat bad/batch.csv)"
sed -n 3p bad/batch.csv | grep -q ',failed,no,.*goal unreachable for profile .wheelchair.' ||
    fail "row 2 should fail on the unreachable goal: $(cat bad/batch.csv)"
sed -n 4p bad/batch.csv | grep -q ',ok,yes,' || fail "row 3 should walk: $(cat bad/batch.csv)"
[ "$(ls bad/walks)" = 003-builtin-adult ] || fail "only row 3 should have a folder: $(ls bad/walks)"

# The summary alone (as the Slurm summary job makes it) keeps the failed rows' reasons.
rm bad/batch.csv
"$WS" batch bad.csv -o bad --summary-only > run3s.log 2>&1 || fail "summary only: $(cat run3s.log)"
sed -n 3p bad/batch.csv | grep -q ',failed,no,.*goal unreachable for profile .wheelchair.' ||
    fail "the summary lost row 2's reason: $(cat bad/batch.csv)"
sed -n 4p bad/batch.csv | grep -q ',ok,yes,' || fail "the summary lost row 3: $(cat bad/batch.csv)"
"$WS" batch bad.csv -o bad --row 3 > run3r.log 2>&1
[ $? -eq 2 ] && grep -q -- "--row" run3r.log || fail "--row 3 of 3 rows should exit 2: $(cat run3r.log)"

# 4. A malformed manifest: exit 2, naming the file, the line and the problem.
printf 'model,subject,profile,start,goal\nnarrow.ply,builtin,adult,"2.5,1,0"\n' > short.csv
"$WS" batch short.csv -o short > run4.log 2>&1
rc=$?
[ $rc -eq 2 ] || fail "malformed manifest: exit $rc, expected 2"
grep -q "short.csv:2: 4 fields where the header names 5" run4.log || fail "message: $(cat run4.log)"
printf 'model,subject,profile,start,goal,speed\n' > col.csv
"$WS" batch col.csv -o col > run5.log 2>&1
[ $? -eq 2 ] && grep -q "col.csv:1: unknown column 'speed'" run5.log || fail "unknown column: $(cat run5.log)"
printf 'model,subject,profile,start,goal\nnarrow.ply,builtin,adult,"2.5,1,0,"8.5,1,0"\n' > quote.csv
"$WS" batch quote.csv -o quote > run6.log 2>&1
[ $? -eq 2 ] && grep -q "quote.csv:2: unterminated quote" run6.log || fail "unterminated quote: $(cat run6.log)"
echo "PASS"
