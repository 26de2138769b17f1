// The model folder: save then load gives the same model; damaged folders give errors that name the file.
#include "model/model_io.h"

#include "core/context.h"
#include "model/model_build.h"
#include "synthetic_room.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

host::EnvironmentModel smallModel() {
    auto room = synth::makeRoom(600, {1e6, 2e6, 300});
    host::Context ctx;
    host::ModelConfig cfg;
    cfg.grid.voxelSize = 0.08;
    auto r = host::buildEnvironmentModel(ctx, cfg, room.cloud);
    EXPECT_TRUE(r.ok()) << r.error().message;
    return std::move(r)->model;
}

} // namespace

TEST(ModelIo, LoadingGivesTheSameModel) {
    const auto dir = testsupport::scratchDir("model-io");
    const auto m = smallModel();
    ASSERT_GT(m.surfaces.size(), 1u);
    auto saved = host::saveModel(m, dir / "model", {{"timings_s", {{"grid", 0.5}}}});
    ASSERT_TRUE(saved.ok()) << saved.error().message;
    for (const char* f : {"points.ply", "grid.vdb", "model.json"})
        EXPECT_TRUE(std::filesystem::exists(dir / "model" / f)) << f;
    auto l = host::loadModel(dir / "model");
    ASSERT_TRUE(l.ok()) << l.error().message;
    EXPECT_EQ(l->origin, m.origin);
    EXPECT_EQ(l->voxelSize, m.voxelSize);
    EXPECT_EQ(l->gridOrigin, m.gridOrigin);
    EXPECT_EQ(l->points, m.points);
    EXPECT_EQ(l->voxels, m.voxels);
    EXPECT_EQ(l->normals, m.normals);
    EXPECT_EQ(l->isWalk, m.isWalk);
    EXPECT_EQ(l->surfaceId, m.surfaceId);
    EXPECT_EQ(l->scannerOrigins, m.scannerOrigins);
    EXPECT_EQ(l->maxSlopeDeg, m.maxSlopeDeg);
    EXPECT_EQ(l->normalRadius, m.normalRadius);
    EXPECT_EQ(l->device, m.device);
    ASSERT_EQ(l->surfaces.size(), m.surfaces.size());
    for (size_t i = 0; i < m.surfaces.size(); ++i) {
        EXPECT_EQ(l->surfaces[i].id, m.surfaces[i].id);
        EXPECT_EQ(l->surfaces[i].area, m.surfaces[i].area);
        EXPECT_EQ(l->surfaces[i].zMin, m.surfaces[i].zMin);
        EXPECT_EQ(l->surfaces[i].zMax, m.surfaces[i].zMax);
        EXPECT_EQ(l->surfaces[i].pointCount, m.surfaces[i].pointCount);
        EXPECT_EQ(l->surfaces[i].centroid, m.surfaces[i].centroid);
    }
    auto j = host::loadModelJson(dir / "model");
    ASSERT_TRUE(j.ok());
    EXPECT_EQ((*j)["timings_s"]["grid"], 0.5) << "extra fields are merged into model.json";
    EXPECT_EQ((*j)["counts"]["points"], m.size());
}

TEST(ModelIo, DamagedFoldersAreClearErrors) {
    const auto dir = testsupport::scratchDir("model-io-bad");
    const auto m = smallModel();
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    auto expectError = [&](const std::string& what, const std::string& needle) {
        auto l = host::loadModel(dir / "m");
        ASSERT_FALSE(l.ok()) << what;
        EXPECT_EQ(l.error().code, host::ErrorCode::BadInput) << what;
        EXPECT_NE(l.error().message.find(needle), std::string::npos) << what << ": " << l.error().message;
    };
    EXPECT_FALSE(host::loadModel(dir / "absent").ok());

    // Truncated points.ply.
    const auto ply = dir / "m" / "points.ply";
    const auto size = std::filesystem::file_size(ply);
    std::filesystem::resize_file(ply, size - 7);
    expectError("truncated ply", "points.ply");
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());

    // A model from another format version.
    auto j = *host::loadModelJson(dir / "m");
    j["format_version"] = 99;
    std::ofstream(dir / "m" / "model.json") << j.dump();
    expectError("version", "different version");
    std::ofstream(dir / "m" / "model.json") << "{ not json";
    expectError("json", "model.json");
    // A "format" that is no string (fuzz_model_folder found it ending in std::terminate).
    j["format_version"] = 0;
    j["format"] = nlohmann::json::array({1, 2});
    std::ofstream(dir / "m" / "model.json") << j.dump();
    expectError("format not a string", "not a walkscan model");
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());

    // A grid file that is not a .vdb.
    std::ofstream(dir / "m" / "grid.vdb") << "garbage";
    expectError("vdb", "grid.vdb");
}

namespace {

std::vector<uint8_t> readBytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::filesystem::path& p, const std::vector<uint8_t>& b) {
    std::ofstream(p, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

/// Names in `dir`, sorted.
std::vector<std::string> listing(const std::filesystem::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace

// NaN in points.ply used to load silently (and change the walk); a NaN or absurd number in model.json too. The folder
// here is consistent (its content id matches), as a buggy writer would leave it: only the values are wrong.
TEST(ModelIo, NonFiniteAndAbsurdValuesAreRefusedNamingFileAndValue) {
    const auto dir = testsupport::scratchDir("model-io-values");
    const auto m = smallModel();
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    const auto ply = dir / "m" / "points.ply";
    const auto original = readBytes(ply);
    const std::string text(original.begin(), original.end());
    const size_t dataAt = text.find("end_header\n") + 11;
    auto expectError = [&](const std::string& what, const std::string& needle) {
        auto l = host::loadModel(dir / "m");
        ASSERT_FALSE(l.ok()) << what;
        EXPECT_EQ(l.error().code, host::ErrorCode::BadInput) << what;
        EXPECT_NE(l.error().message.find(needle), std::string::npos) << what << ": " << l.error().message;
    };
    // A record's float at `offset` set to `v`, with model.json's content id following the bytes.
    auto patch = [&](size_t record, size_t offset, float v) {
        auto b = original;
        std::memcpy(&b[dataAt + record * 29 + offset], &v, 4);
        writeBytes(ply, b);
        auto j = *host::loadModelJson(dir / "m");
        j["content_id"] = host::contentIdOf(b.data(), b.size());
        std::ofstream(dir / "m" / "model.json") << j.dump();
    };
    patch(3, 4, std::nanf(""));
    expectError("nan y", "points.ply: point 3 has y = nan");
    patch(5, 0, 3e38f);
    expectError("far x", "points.ply: point 5 has x = ");
    patch(7, 12, std::nanf(""));
    expectError("nan normal", "points.ply: point 7 has a normal of length nan");

    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    auto j = *host::loadModelJson(dir / "m");
    j["voxel_size"] = 1e30;
    std::ofstream(dir / "m" / "model.json") << j.dump();
    expectError("voxel size", "model.json: voxel_size is 1e+30, outside [0.0001, 10]");
    j = *host::loadModelJson(dir / "m");
    j["voxel_size"] = m.voxelSize;
    j["origin"] = {1e300, 0, 0};
    std::ofstream(dir / "m" / "model.json") << j.dump();
    expectError("origin", "model.json: origin has the value 1e+300, outside ±1e9 m");
}

// A points.ply of another model beside this model.json (the folder mixes two models) is refused.
TEST(ModelIo, APointsFileOfAnotherModelIsRefused) {
    const auto dir = testsupport::scratchDir("model-io-mixed");
    const auto m = smallModel();
    ASSERT_TRUE(host::saveModel(m, dir / "a").ok());
    auto b = m;
    b.points[0].x += 0.01f;
    ASSERT_TRUE(host::saveModel(b, dir / "b").ok());
    const auto bPly = readBytes(dir / "b" / "points.ply");
    EXPECT_EQ((*host::loadModelJson(dir / "b"))["content_id"], host::contentIdOf(bPly.data(), bPly.size()));
    EXPECT_NE((*host::loadModelJson(dir / "a"))["content_id"], (*host::loadModelJson(dir / "b"))["content_id"]);
    std::filesystem::copy_file(dir / "b" / "points.ply", dir / "a" / "points.ply",
                               std::filesystem::copy_options::overwrite_existing);
    auto l = host::loadModel(dir / "a");
    ASSERT_FALSE(l.ok());
    EXPECT_NE(l.error().message.find("points.ply: content id"), std::string::npos) << l.error().message;
    EXPECT_NE(l.error().message.find("mixes files of two models"), std::string::npos) << l.error().message;
}

// A reused folder is replaced whole: a graph of the old model does not survive beside the new one; a folder holding
// files that are not a model's is refused (and left alone); a folder below a file is refused before any writing.
TEST(ModelIo, AReusedFolderHoldsOnlyTheNewModel) {
    const auto dir = testsupport::scratchDir("model-io-reuse");
    const auto m = smallModel();
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    std::ofstream(dir / "m" / "graph.bin") << "the old model's graph";
    std::ofstream(dir / "m" / "graph.json") << "{}";
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    EXPECT_EQ(listing(dir / "m"), (std::vector<std::string>{"grid.vdb", "model.json", "points.ply"}));
    EXPECT_EQ(listing(dir), (std::vector<std::string>{"m"})) << "no temporary folder left beside it";

    std::ofstream(dir / "m" / "notes.txt") << "mine";
    auto refused = host::saveModel(m, dir / "m");
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(refused.error().message.find("holds notes.txt, which is not part of a model"), std::string::npos)
        << refused.error().message;
    EXPECT_TRUE(std::filesystem::exists(dir / "m" / "notes.txt"));

    std::ofstream(dir / "file") << "x";
    auto below = host::checkModelFolder(dir / "file" / "m");
    ASSERT_FALSE(below.ok());
    EXPECT_EQ(below.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(below.error().message.find("file is not a folder"), std::string::npos) << below.error().message;
    EXPECT_TRUE(host::checkModelFolder(dir / "new" / "deeper").ok());
    EXPECT_FALSE(std::filesystem::exists(dir / "new")) << "the check writes nothing";
}

// A full disk (here: a file-size limit) in the middle of a save leaves the old folder as it was and no temporary
// files; before, points.ply.tmp stayed behind.
TEST(ModelIo, AFailedSaveLeavesTheOldFolderAndNoTemporaryFiles) {
    const auto dir = testsupport::scratchDir("model-io-full");
    const auto m = smallModel();
    ASSERT_GT(m.size() * 29, 8192u) << "points.ply must be larger than the limit below";
    ASSERT_TRUE(host::saveModel(m, dir / "m").ok());
    const auto before = readBytes(dir / "m" / "points.ply");
    for (const char* target : {"m", "new"}) {
        const pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            std::signal(SIGXFSZ, SIG_IGN); // a write past the limit fails with EFBIG instead of killing the process
            rlimit lim{8192, 8192};
            setrlimit(RLIMIT_FSIZE, &lim);
            auto st = host::saveModel(m, dir / target);
            _exit(st.ok() ? 0 : (st.error().code == host::ErrorCode::Runtime ? 3 : 4));
        }
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 3) << target << ": the save fails with a runtime error (disk full)";
        EXPECT_EQ(listing(dir), (std::vector<std::string>{"m"})) << target << ": no temporary folder is left";
        EXPECT_EQ(listing(dir / "m"), (std::vector<std::string>{"grid.vdb", "model.json", "points.ply"})) << target;
        EXPECT_EQ(readBytes(dir / "m" / "points.ply"), before) << target << ": the old model is intact";
    }
    EXPECT_TRUE(host::loadModel(dir / "m").ok());
}

// The folder written in two steps (points.ply and grid.vdb in the background while the caller builds the graph):
// finished, it holds the same files as saveModel's, the caller's files included; abandoned (an error or a
// cancellation before finish), it leaves the old folder as it was and no temporary folder.
TEST(ModelIo, AModelFolderWrittenInTwoStepsIsWholeOrAbsent) {
    const auto dir = testsupport::scratchDir("model-io-two-steps");
    const auto m = std::make_shared<const host::EnvironmentModel>(smallModel());
    auto more = [](const std::filesystem::path& folder, const std::string& id) -> host::Status {
        std::ofstream(folder / "graph.json") << id;
        return host::Ok{};
    };
    ASSERT_TRUE(host::saveModel(*m, dir / "one", {}, more).ok());
    {
        auto w = host::ModelFolderWrite::begin(m, dir / "two");
        ASSERT_TRUE(w.ok()) << w.error().message;
        auto st = (*w)->finish({}, more);
        ASSERT_TRUE(st.ok()) << st.error().message;
        EXPECT_FALSE((*w)->finish().ok()) << "finish runs once";
    }
    EXPECT_EQ(listing(dir / "two"), (std::vector<std::string>{"graph.json", "grid.vdb", "model.json", "points.ply"}));
    for (const char* f : {"points.ply", "model.json", "graph.json"})
        EXPECT_EQ(readBytes(dir / "two" / f), readBytes(dir / "one" / f)) << f;
    // grid.vdb: the same bytes but for the random UUID (36 characters) OpenVDB writes into every file's header.
    const auto vdbOne = readBytes(dir / "one" / "grid.vdb"), vdbTwo = readBytes(dir / "two" / "grid.vdb");
    ASSERT_EQ(vdbOne.size(), vdbTwo.size());
    size_t differ = 0;
    for (size_t i = 0; i < vdbOne.size(); ++i) differ += vdbOne[i] != vdbTwo[i] ? 1 : 0;
    EXPECT_LE(differ, 36u);
    const auto before = readBytes(dir / "two" / "points.ply");
    for (const char* target : {"two", "three"}) {
        auto w = host::ModelFolderWrite::begin(m, dir / target);
        ASSERT_TRUE(w.ok()) << w.error().message;
        w->reset(); // abandoned: the background writes are joined and their folder removed
        EXPECT_EQ(listing(dir), (std::vector<std::string>{"one", "two"})) << target << ": no temporary folder is left";
        EXPECT_EQ(readBytes(dir / "two" / "points.ply"), before) << target << ": the old model is intact";
    }
    std::ofstream(dir / "two" / "notes.txt") << "mine";
    auto refused = host::ModelFolderWrite::begin(m, dir / "two");
    ASSERT_FALSE(refused.ok()) << "the folder is checked before anything is written";
    EXPECT_EQ(refused.error().code, host::ErrorCode::BadInput);
}
