#pragma once
// A private X server for one test process: starts Xvfb on a free display (-displayfd, so parallel tests never race
// for a number), exports DISPLAY, and stops the server when it goes out of scope. Tests that need a window use it
// and skip visibly when Xvfb is not installed.

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <string>

#include <fcntl.h>
#include <poll.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

namespace testsupport {

class XvfbDisplay {
  public:
    XvfbDisplay(int width = 1280, int height = 800) {
        int fds[2];
        if (pipe(fds) != 0) return;
        const std::string screen = std::to_string(width) + "x" + std::to_string(height) + "x24";
        m_pid = fork();
        if (m_pid == 0) {
            close(fds[0]);
            int devnull = open("/dev/null", O_WRONLY);
            if (devnull >= 0) {
                dup2(devnull, 1);
                dup2(devnull, 2);
            }
            const std::string fd = std::to_string(fds[1]);
            execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", screen.c_str(), "-nolisten", "tcp",
                   "-noreset", static_cast<char*>(nullptr));
            _exit(127);
        }
        close(fds[1]);
        if (m_pid < 0) {
            close(fds[0]);
            return;
        }
        // Xvfb writes the display number once it accepts connections; give it 20 s on a loaded machine.
        std::string number;
        pollfd p{fds[0], POLLIN, 0};
        while (poll(&p, 1, 20000) > 0) {
            char c = 0;
            if (read(fds[0], &c, 1) != 1 || c == '\n') break;
            number += c;
        }
        close(fds[0]);
        if (number.empty()) {
            stop();
            return;
        }
        m_display = ":" + number;
        setenv("DISPLAY", m_display.c_str(), 1);
        unsetenv("WAYLAND_DISPLAY");
    }
    XvfbDisplay(const XvfbDisplay&) = delete;
    XvfbDisplay& operator=(const XvfbDisplay&) = delete;
    ~XvfbDisplay() { stop(); }

    bool ok() const { return !m_display.empty(); }
    const std::string& display() const { return m_display; }

  private:
    void stop() {
        if (m_pid > 0) {
            kill(m_pid, SIGTERM);
            int status = 0;
            waitpid(m_pid, &status, 0);
            m_pid = -1;
        }
    }
    pid_t m_pid = -1;
    std::string m_display;
};

} // namespace testsupport

/// Starts a private Xvfb for the rest of the test, or skips visibly when that is impossible.
#define WS_REQUIRE_XVFB(var)                                                                                           \
    testsupport::XvfbDisplay var;                                                                                      \
    if (!var.ok()) GTEST_SKIP() << "Xvfb could not start (Debian package xvfb), skipping a window test"
