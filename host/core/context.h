#pragma once
// The build context every pipeline stage takes first: logging, per-stage timers, progress and cancellation.
// It is injected, never global, so the CLI, the UI and tests each decide where messages and progress go.

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace host {

enum class LogLevel { Debug, Info, Warning, Error };

struct StageTiming {
    std::string stage;  ///< short stage name, e.g. "downsample"; "graph: spans" is a phase inside stage "graph"
    double seconds = 0; ///< wall-clock seconds
    /// A phase timed inside another stage ("stage: phase"): shown, but not added to totals a second time.
    bool isPhase() const { return stage.find(": ") != std::string::npos; }
};

class Context {
  public:
    using LogSink = std::function<void(LogLevel, std::string_view)>;
    /// Called with a stage name and a completed fraction in [0, 1]; 1 means the stage finished.
    using ProgressSink = std::function<void(std::string_view stage, double fraction)>;

    Context() = default;
    Context(LogSink log, ProgressSink progress) : m_log(std::move(log)), m_progress(std::move(progress)) {}
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    void log(LogLevel level, std::string_view message) const;
    void info(std::string_view message) const { log(LogLevel::Info, message); }
    void warn(std::string_view message) const { log(LogLevel::Warning, message); }
    void debug(std::string_view message) const { log(LogLevel::Debug, message); }

    /// Thread-safe; cheap enough to call every few thousand items.
    void progress(std::string_view stage, double fraction) const;

    void cancel() { m_cancelled.store(true); }
    bool isCancelled() const { return m_cancelled.load(std::memory_order_relaxed); }

    void addTiming(std::string stage, double seconds);
    std::vector<StageTiming> timings() const;
    double totalSeconds() const;

  private:
    LogSink m_log;
    ProgressSink m_progress;
    std::atomic<bool> m_cancelled{false};
    mutable std::mutex m_mutex;
    std::vector<StageTiming> m_timings;
};

/// Records the wall-clock time of its scope as one stage timing in the context.
class ScopedTimer {
  public:
    ScopedTimer(Context& ctx, std::string stage)
        : m_ctx(&ctx), m_stage(std::move(stage)), m_start(std::chrono::steady_clock::now()) {}
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;
    ~ScopedTimer() { stop(); }
    /// Stops early and returns the seconds; later calls return the first figure.
    double stop();

  private:
    Context* m_ctx;
    std::string m_stage;
    std::chrono::steady_clock::time_point m_start;
    double m_seconds = -1;
};

/// Monotonic wall-clock seconds since an arbitrary epoch, for benchmarks and timing tables.
double nowSeconds();

} // namespace host
