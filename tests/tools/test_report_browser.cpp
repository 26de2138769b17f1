// The demo's report in a real browser (Debian's chromium, headless): it renders with no console errors and the
// screenshot is not blank. Skips visibly when chromium is absent.
#include "report/image.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sys/wait.h>

namespace fs = std::filesystem;

TEST(ReportBrowser, OpensWithoutConsoleErrorsAndRendersTheReport) {
    const fs::path report = fs::path(WALKSCAN_DEMO_DIR) / "report.html";
    ASSERT_TRUE(fs::exists(report)) << "run cli.demo_small first";
    const char* chromium = "/usr/bin/chromium";
    if (!fs::exists(chromium)) GTEST_SKIP() << "chromium is not installed (Debian package chromium): skipping";
    const fs::path dir = testsupport::scratchDir("report-browser");
    const fs::path shot = dir / "report.png", log = dir / "chromium.log";
    const std::string cmd = std::string(chromium) +
                            " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                            " --disable-background-networking --disable-component-update --disable-sync"
                            " --user-data-dir=" +
                            (dir / "profile").string() +
                            " --enable-logging=stderr --v=0 --window-size=1400,2400 --screenshot=" + shot.string() +
                            " file://" + fs::absolute(report).string() + " > " + log.string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << cmd;
    std::ifstream in(log);
    std::string line, errors;
    while (std::getline(in, line))
        if (line.find("CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos ||
            line.find("ERR_FILE_NOT_FOUND") != std::string::npos ||
            line.find("Failed to load resource") != std::string::npos)
            errors += line + "\n";
    EXPECT_TRUE(errors.empty()) << "console errors:\n" << errors;
    auto png = host::readPng(shot);
    ASSERT_TRUE(png.ok()) << png.error().message << "\n(chromium exit " << WEXITSTATUS(status) << ")";
    EXPECT_GT(host::countDistinctColours(*png), 50u) << "the screenshot shows the report's pictures";
}
