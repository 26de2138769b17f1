// Bad input over every command, as a user meets it: each case names the input file it makes, the command line, the
// exit code and a fragment of the message. Then the lying-header file under a memory limit a user can measure.
#include "test_data.h"

#include "gait/database.h"
#include "gait/export.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"

#include "run_cli.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

/// A 2 × 2 m floor and a wall, enough for a model with a navigation graph.
void writeFloorScan(const fs::path& file) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 2);
    std::ofstream f(file);
    for (int i = 0; i < 10000; ++i) f << u(rng) << " " << u(rng) << " 0\n";
    for (int i = 0; i < 10000; ++i) f << u(rng) << " 0 " << u(rng) << "\n";
}

/// The built-in gait cut to about one cycle: one or two steps led by each foot, too few to walk with.
void writeShortClip(const fs::path& file) {
    host::DefaultGaitConfig cfg;
    cfg.cycles = 1.2;
    ASSERT_TRUE(host::writeMotionBvh(file, host::defaultGaitMotion(cfg)).ok());
}

std::vector<uint8_t> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A copy of the fixture's good model folder with its graph changed by `mutate` (and saved with its model id).
void graphVariant(const fs::path& good, const fs::path& dir, const std::function<void(host::NavGraph&)>& mutate) {
    fs::copy(good, dir, fs::copy_options::recursive);
    auto g = host::loadNavGraph(dir);
    ASSERT_TRUE(g.ok()) << g.error().message;
    mutate(*g);
    ASSERT_TRUE(host::saveNavGraph(*g, dir).ok());
}

/// A copy of the good model with point 0's x set to NaN and model.json's content id following (values wrong, folder
/// consistent); its graph is rebuilt from nothing, so it keeps the old one's id and is refused only for the value.
void nanPointVariant(const fs::path& good, const fs::path& dir) {
    fs::copy(good, dir, fs::copy_options::recursive);
    auto b = readBytes(dir / "points.ply");
    const std::string text(b.begin(), b.end());
    const float nan = std::nanf("");
    std::memcpy(&b[text.find("end_header\n") + 11], &nan, 4);
    std::ofstream(dir / "points.ply", std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    auto j = *host::loadModelJson(dir);
    j["content_id"] = host::contentIdOf(b.data(), b.size());
    std::ofstream(dir / "model.json") << j.dump();
}

class BadInput : public ::testing::Test {
  protected:
    static fs::path dir;
    static void SetUpTestSuite() {
        dir = testsupport::scratchDir("bad-input");
        writeFloorScan(dir / "floor.xyz");
        std::string err;
        auto r = testsupport::runWalkscan("model '" + (dir / "floor.xyz").string() + "' -o '" +
                                              (dir / "good").string() + "' --voxel 0.05 --device cpu",
                                          &err);
        ASSERT_EQ(r.code, 0) << err;
        ASSERT_TRUE(fs::exists(dir / "good" / "graph.bin")) << "the fixture model has a navigation graph";
    }
};
fs::path BadInput::dir;

struct Case {
    std::string name;                          ///< the input it makes (a file or folder under the scratch dir)
    std::function<void(const fs::path&)> make; ///< writes it (path = scratch dir / name)
    std::string args;                          ///< the command line; '@' stands for the scratch dir
    int code;                                  ///< expected exit code
    std::string fragment;                      ///< expected in stderr
};

std::function<void(const fs::path&)> text(const std::string& content) {
    return [content](const fs::path& p) { std::ofstream(p, std::ios::binary) << content; };
}

std::string expand(const std::string& args, const fs::path& dir) {
    std::string out;
    for (char c : args) out += c == '@' ? "'" + dir.string() + "'" : std::string(1, c);
    return out;
}

} // namespace

TEST_F(BadInput, EveryCommandRefusesBadInputWithExitTwoAndAReason) {
    const std::string plyHead = "ply\nformat binary_little_endian 1.0\nelement vertex ";
    const std::string xyz = "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    const fs::path good = dir / "good";
    const std::vector<Case> cases = {
        // model
        {"v200m.ply", text(plyHead + "200000000" + xyz + std::string(1200, '\0')), "model @/v200m.ply -o @/out1", 2,
         "v200m.ply: the header says 200000000 vertices, but the 1200 bytes that follow hold at most 100"},
        {"e30.pts", text("1e30\n1 2 3\n"), "model @/e30.pts -o @/out2", 2, "e30.pts: the header says 1e+30 points"},
        {"big.pts", text("1000000000000\n1 2 3\n"), "model @/big.pts -o @/out3", 2,
         "the header says 1000000000000 points (count line)"},
        {"folder.ply", [](const fs::path& p) { fs::create_directories(p); }, "model @/folder.ply -o @/out4", 2,
         "folder.ply: is a folder, not a file"},
        {"f99.las",
         [](const fs::path& p) {
             std::string b(227, '\0');
             std::memcpy(b.data(), "LASF", 4);
             b[24] = 1, b[25] = 2, b[94] = char(227), b[96] = char(227), b[104] = 99, b[105] = 20;
             std::ofstream(p, std::ios::binary) << b;
         },
         "model @/f99.las -o @/out5", 2, "f99.las: unsupported point data format 99"},
        {"esc.ply", text("ply\nformat ascii 1.0\n\x1b[31mred\nend_header\n"), "model @/esc.ply -o @/out6", 2,
         "unknown header keyword '\\x1b[31mred'"},
        {"blocker", text("a file"), "model @/floor.xyz -o @/blocker/model", 2,
         "blocker/model: cannot write the model folder: "},
        {"mine", [](const fs::path& p) { fs::create_directories(p), std::ofstream(p / "notes.txt") << "x"; },
         "model @/floor.xyz -o @/mine", 2, "holds notes.txt, which is not part of a model"},
        // graph
        {"nanpoint", [&](const fs::path& p) { nanPointVariant(good, p); }, "graph @/nanpoint --rebuild", 2,
         "points.ply: point 0 has x = nan"},
        {"negradius",
         [&](const fs::path& p) { graphVariant(good, p, [](host::NavGraph& g) { g.nodes[0].radius = -1; }); },
         "graph @/negradius", 2, "node 0 has a negative radius (-1 m)"},
        {"nancell",
         [&](const fs::path& p) { graphVariant(good, p, [](host::NavGraph& g) { g.cellSize = std::nan(""); }); },
         "graph @/nancell", 2, "cell size nan m is outside (0, 1]"},
        {"othermodel",
         [&](const fs::path& p) {
             graphVariant(good, p, [](host::NavGraph& g) { g.modelId = "fnv1a64:0123456789abcdef"; });
         },
         "graph @/othermodel", 2, "built on another model (model id fnv1a64:0123456789abcdef"},
        // route
        {"farnode",
         [&](const fs::path& p) { graphVariant(good, p, [](host::NavGraph& g) { g.nodes[0].position.x = 3e38f; }); },
         "route @/farnode --start 1,1,0 --goal 1.5,1.5,0", 2, "node 0 has x = 3.00000001e+38 m, outside ±100 km"},
        {"hugeradius",
         [&](const fs::path& p) { graphVariant(good, p, [](host::NavGraph& g) { g.nodes[0].radius = 1e30f; }); },
         "route @/hugeradius --start 1,1,0 --goal 1.5,1.5,0", 2, "node 0 has a radius of 1.00000002e+30 m"},
        {"nanpoint2", [&](const fs::path& p) { nanPointVariant(good, p); },
         "route @/nanpoint2 --start 1,1,0 --goal 1.5,1.5,0", 2, "points.ply: point 0 has x = nan"},
        // walk
        {"short.bvh", [](const fs::path& p) { writeShortClip(p); },
         "walk @/good --subject @/short.bvh --start 1,1,0 --goal 1.5,1.5,0 -o @/walk1", 2, "too short to walk"},
        {"nanpoint3", [&](const fs::path& p) { nanPointVariant(good, p); },
         "walk @/nanpoint3 --start 1,1,0 --goal 1.5,1.5,0 -o @/walk2", 2, "points.ply: point 0 has x = nan"},
        // run
        {"blocker2", text("a file"), "run @/floor.xyz --start 1,1,0 --goal 1.5,1.5,0 -o @/blocker2/out", 2,
         "cannot create output folder"},
        {"v200m_run.ply", text(plyHead + "200000000" + xyz + std::string(1200, '\0')),
         "run @/v200m_run.ply --start 1,1,0 --goal 1.5,1.5,0 -o @/run2", 2, "the header says 200000000 vertices"},
        {"short2.bvh", [](const fs::path& p) { writeShortClip(p); },
         "run @/good --subject @/short2.bvh --start 1,1,0 --goal 1.5,1.5,0 -o @/run3", 2, "too short to walk"},
        // validate
        {"cut.bvh", text("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"),
         "validate --reference @/cut.bvh --target @/cut.bvh", 2, "cut.bvh"},
        {"clipfolder.bvh", [](const fs::path& p) { fs::create_directories(p); },
         "validate --reference @/clipfolder.bvh --target @/clipfolder.bvh", 2,
         "clipfolder.bvh: is a folder, not a file"},
        // subjects: an unusable clip is listed, marked, and named on stderr; a folder without clips is refused
        {"short3.bvh", [](const fs::path& p) { writeShortClip(p); }, "subjects @/short3.bvh", 0,
         "short3: too short to walk: "},
        {"noclips", [](const fs::path& p) { fs::create_directories(p); }, "subjects @/noclips", 2,
         "no .bvh or .c3d clips in the folder"},
        // scene
        {"bad.json", text("{ not json"), "scene @/bad.json -o @/s.ply", 2, "bad.json: not valid JSON"},
        {"nan.obj", text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n"), "scene --mesh @/nan.obj -o @/s2.ply", 2,
         "nan.obj: line 3"},
    };
    for (const auto& c : cases) {
        c.make(dir / c.name);
        std::string err;
        const auto t0 = std::chrono::steady_clock::now();
        auto r = testsupport::runWalkscan(expand(c.args, dir), &err);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_EQ(r.code, c.code) << c.name << ": walkscan " << c.args << "\n" << err;
        EXPECT_NE(err.find(c.fragment), std::string::npos) << c.name << ": walkscan " << c.args << "\n" << err;
        EXPECT_EQ(err.find('\x1b'), std::string::npos) << c.name << ": no raw escape character reaches the terminal";
        EXPECT_LT(s, 60.0) << c.name;
    }
    EXPECT_FALSE(fs::exists(dir / "blocker2" / "out"));
}

// `subjects --json` says a clip is unusable and why; a normal clip is usable.
TEST_F(BadInput, SubjectsJsonMarksAClipTooShortToWalk) {
    writeShortClip(dir / "short4.bvh");
    auto r = testsupport::runWalkscan("subjects '" + (dir / "short4.bvh").string() + "' --json");
    ASSERT_EQ(r.code, 0);
    auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["subjects"].size(), 1u);
    EXPECT_EQ(j["subjects"][0]["usable"], false);
    EXPECT_NE(j["subjects"][0]["unusable_reason"].get<std::string>().find("a walk needs at least 2 of each"),
              std::string::npos)
        << j.dump(2);
    auto builtin = nlohmann::json::parse(testsupport::runWalkscan("subjects --json").out);
    EXPECT_EQ(builtin["subjects"][0]["usable"], true);
    EXPECT_TRUE(builtin["subjects"][0]["unusable_reason"].is_null());
}

// A 1.2 MB binary PLY whose header says 200 M vertices: refused in well under a second with a peak resident size far
// below 100 MB. Before, it reached 4.78 GB resident before it was refused (11.7 s).
TEST_F(BadInput, A200MillionVertexHeaderIsRefusedWithLittleMemory) {
    const fs::path file = dir / "liar.ply";
    {
        std::ofstream f(file, std::ios::binary);
        f << "ply\nformat binary_little_endian 1.0\nelement vertex 200000000\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n";
        const std::string chunk(1 << 20, '\0');
        f << chunk << chunk.substr(0, 300000); // 1.3 MB of records
    }
    const std::string out = (dir / "liar-model").string();
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const int devnull = open("/dev/null", O_WRONLY);
        dup2(devnull, 1), dup2(devnull, 2);
        execl(WALKSCAN_BIN, WALKSCAN_BIN, "model", file.c_str(), "-o", out.c_str(), "--device", "cpu",
              static_cast<char*>(nullptr));
        _exit(127);
    }
    int status = 0;
    rusage usage{};
    ASSERT_EQ(wait4(pid, &status, 0, &usage), pid);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const double peakMb = double(usage.ru_maxrss) / 1024.0; // Linux: kilobytes
    std::printf("200 M-vertex header, 1.3 MB file: exit %d in %.2f s, peak resident %.1f MB\n", WEXITSTATUS(status),
                seconds, peakMb);
    EXPECT_LT(peakMb, 100.0);
    EXPECT_FALSE(fs::exists(out)) << "nothing is written for a refused scan";
}
