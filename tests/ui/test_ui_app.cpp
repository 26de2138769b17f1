// walkscan-ui as a user runs it: without a display, with a bad script, and scripted under a private Xvfb.
#include "report/image.h"

#include "test_data.h"
#include "xvfb.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include <sys/wait.h>

namespace {

struct ProcessRun {
    int code = -1;
    std::string output;
};

// Runs a shell command line, capturing stdout and stderr together.
ProcessRun run(const std::string& command) {
    ProcessRun r;
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    size_t n = 0;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
    int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

const std::string UI = WALKSCAN_UI_EXE;

void writeFile(const std::filesystem::path& path, const std::string& text) {
    std::ofstream f(path);
    f << text;
}

TEST(UiApp, WithoutADisplayExitsNonZeroWithAClearMessage) {
    ProcessRun r = run("env -u DISPLAY -u WAYLAND_DISPLAY " + UI);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("no display"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("xvfb-run"), std::string::npos) << r.output;
}

TEST(UiApp, BadScriptIsABadInputNamingTheLine) {
    auto dir = testsupport::scratchDir("ui-bad-script");
    writeFile(dir / "s.txt", "wait-frames 2\nteleport 1,2,3\n");
    // The script is read before any window opens, so this needs no display.
    ProcessRun r = run("env -u DISPLAY " + UI + " --script " + (dir / "s.txt").string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("s.txt:2: teleport: unknown command"), std::string::npos) << r.output;
}

TEST(UiApp, UnknownOptionIsUsageError) {
    ProcessRun r = run(UI + " --frobnicate");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--frobnicate"), std::string::npos);
}

TEST(UiApp, ScriptTakesAScreenshotOfThePanelAndExitsCleanly) {
    WS_REQUIRE_XVFB(display);
    auto dir = testsupport::scratchDir("ui-script-smoke");
    writeFile(dir / "s.txt", "wait-frames 3\nscreenshot " + (dir / "shot.png").string() + "\nquit\n");
    ProcessRun r = run(UI + " --size 800x600 --script " + (dir / "s.txt").string() + " --summary " +
                (dir / "summary.json").string());
    ASSERT_EQ(r.code, 0) << r.output;
    auto img = host::readPng(dir / "shot.png");
    ASSERT_TRUE(img.ok()) << img.error().message;
    EXPECT_EQ(img->width, 800);
    EXPECT_EQ(img->height, 600);
    // The panel's text and widgets alone give dozens of colours; a blank frame has one.
    EXPECT_GT(host::countDistinctColours(*img), 20u);
    std::ifstream f(dir / "summary.json");
    nlohmann::json s = nlohmann::json::parse(f);
    EXPECT_EQ(s["validation_messages"], 0);
    EXPECT_GE(s["frames"].get<int>(), 4);
}

} // namespace
