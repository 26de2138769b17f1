#pragma once
// The script interpreter: runs the commands of a parsed script (script.h) against the App, a few per frame. A command
// that waits (wait-build, wait-frames, a job still running) returns false and is called again on the next frame; the
// first failure ends the script with its exit code (2 bad script or input, 1 runtime), through App::fail.

#include "ui/app/script.h"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace ui {

class App;

class ScriptRunner {
  public:
    /// `source` names the script in messages ("FILE:LINE: ..."). The app outlives the runner.
    ScriptRunner(App& app, std::filesystem::path source, std::vector<ScriptCommand> commands);

    /// Runs commands until one waits, a screenshot is asked for (it shows this very frame), or the script ends (the
    /// app then quits). Called once per frame.
    void step();

  private:
    /// False: the command waits (call again next frame).
    bool execute(const ScriptCommand& c);
    bool executeJobCommand(const ScriptCommand& c);  // open, build, route and their waits, screenshot
    bool executeWalkCommand(const ScriptCommand& c); // walk, its wait, playback, export
    bool executeViewCommand(const ScriptCommand& c); // camera, layer, colour-by, wait-refined, wait-frames
    bool executeSet(const ScriptCommand& c);
    /// Fails the script with "FILE:LINE: message" and `exitCode`; returns true (the command is done).
    bool fail(const ScriptCommand& c, const std::string& message, int exitCode);

    App* m_app;
    std::filesystem::path m_source;
    std::vector<ScriptCommand> m_commands;
    size_t m_pos = 0;
    uint64_t m_waitUntilFrame = 0;
    double m_waitDeadline = 0;
    bool m_waiting = false;
    bool m_commandStarted = false;
};

} // namespace ui
