// `walkscan model --device gpu` (lavapipe) gives the summary the CPU reference gives.
#include "test_data.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <sys/wait.h>

namespace {

nlohmann::json runJson(const std::string& args, int& code) {
    std::string out;
    FILE* p = popen((std::string(WALKSCAN_BIN) + " " + args + " 2>/dev/null").c_str(), "r");
    std::array<char, 4096> buf;
    size_t n;
    while (p && (n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
    const int status = p ? pclose(p) : -1;
    code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return nlohmann::json::parse(out, nullptr, false);
}

} // namespace

TEST(CmdModelGpu, GpuAndCpuDevicesAgree) {
    const auto dir = testsupport::scratchDir("cmd-model-gpu");
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 3);
    {
        std::ofstream f(dir / "room.xyz");
        for (int i = 0; i < 30000; ++i) f << u(rng) << " " << u(rng) << " 0\n";       // floor
        for (int i = 0; i < 30000; ++i) f << u(rng) << " " << u(rng) << " 2.5\n";     // ceiling
        for (int i = 0; i < 20000; ++i) f << u(rng) << " 0 " << u(rng) * 0.8 << "\n"; // wall
    }
    int codeGpu = -1, codeCpu = -1;
    const std::string common = (dir / "room.xyz").string() + " --voxel 0.05 --origin room.xyz=1.5,1.5,1.2 --json";
    auto g = runJson("model " + common + " -o " + (dir / "g").string() + " --device gpu", codeGpu);
    auto c = runJson("model " + common + " -o " + (dir / "c").string() + " --device cpu", codeCpu);
    ASSERT_EQ(codeGpu, 0);
    ASSERT_EQ(codeCpu, 0);
    EXPECT_NE(g["device"].get<std::string>().find("gpu"), std::string::npos);
    EXPECT_EQ(c["device"], "cpu");
    EXPECT_EQ(g["voxels"], c["voxels"]);
    // Labels may differ on 0.1 % of voxels (the agreement bound).
    EXPECT_NEAR(g["walk_points"].get<double>(), c["walk_points"].get<double>(), 0.001 * c["voxels"].get<double>());
    EXPECT_EQ(g["surfaces"]["count"], c["surfaces"]["count"]);
    EXPECT_EQ(g["surfaces"]["count"], 1) << "the floor; the ceiling faces down";
}
