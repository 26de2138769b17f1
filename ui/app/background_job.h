#pragma once
// Long work (building the model, computing a walk) off the frame loop: one worker thread per job with its own
// host::Context, whose progress, log and stage timings the panels read while it runs; cancel() asks the stages to
// stop through Context::cancel(). The frame loop only polls; it never waits on a job.

#include "core/context.h"
#include "core/result.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ui {

struct JobProgress {
    std::string stage;   ///< the stage that reported last
    double fraction = 0; ///< its completed fraction [0, 1]
};

class JobBase {
  public:
    JobBase() = default;
    JobBase(const JobBase&) = delete;
    JobBase& operator=(const JobBase&) = delete;
    virtual ~JobBase();

    bool isRunning() const { return m_running.load(); }
    void cancel();
    /// Waits for the work's thread to end (soon after cancel(): the stages check it).
    void join();
    JobProgress progress() const;
    /// Stage timings recorded so far (finished stages).
    std::vector<host::StageTiming> timings() const;
    std::vector<std::string> logTail(size_t n = 8) const;
    double elapsedSeconds() const;
    const std::string& name() const { return m_name; }

  protected:
    void launch(std::string name, std::function<void(host::Context&)> body);

  private:
    std::string m_name;
    std::unique_ptr<host::Context> m_ctx;
    std::thread m_thread;
    std::atomic<bool> m_running{false};
    mutable std::mutex m_mutex;
    JobProgress m_progress;
    std::vector<std::string> m_log;
    double m_start = 0, m_end = 0;
};

/// A job producing a T. Start it, poll isRunning()/hasResult(), take the result once.
template <class T> class BackgroundJob : public JobBase {
  public:
    using Work = std::function<host::Result<T>(host::Context&)>;
    ~BackgroundJob() override {
        cancel();
        join();
    }

    /// Starts the work; a job still running is cancelled and joined first.
    void start(std::string name, Work work) {
        cancel();
        join();
        {
            std::lock_guard lock(m_resultMutex);
            m_result.reset();
        }
        launch(std::move(name), [this, work = std::move(work)](host::Context& ctx) {
            host::Result<T> r = work(ctx);
            std::lock_guard lock(m_resultMutex);
            m_result.emplace(std::move(r));
        });
    }

    /// True once the work has finished and its result has not been taken yet.
    bool hasResult() const {
        if (isRunning()) return false;
        std::lock_guard lock(m_resultMutex);
        return m_result.has_value();
    }
    /// The result (precondition: hasResult()).
    host::Result<T> take() {
        join();
        std::lock_guard lock(m_resultMutex);
        host::Result<T> r = std::move(*m_result);
        m_result.reset();
        return r;
    }

  private:
    mutable std::mutex m_resultMutex;
    std::optional<host::Result<T>> m_result;
};

} // namespace ui
