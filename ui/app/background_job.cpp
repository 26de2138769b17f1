#include "ui/app/background_job.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace ui {

JobBase::~JobBase() {
    join();
}

void JobBase::launch(std::string name, std::function<void(host::Context&)> body) {
    m_name = std::move(name);
    {
        std::lock_guard lock(m_mutex);
        m_progress = {};
        m_log.clear();
        m_start = host::nowSeconds();
        m_end = 0;
    }
    m_ctx = std::make_unique<host::Context>(
        [this](host::LogLevel level, std::string_view msg) {
            if (level == host::LogLevel::Debug) return;
            std::lock_guard lock(m_mutex);
            m_log.emplace_back(msg);
            if (m_log.size() > 200) m_log.erase(m_log.begin());
        },
        [this](std::string_view stage, double fraction) {
            std::lock_guard lock(m_mutex);
            m_progress.stage = std::string(stage);
            m_progress.fraction = fraction;
        });
    m_running.store(true);
    m_thread = std::thread([this, body = std::move(body)] {
        // The work runs at a lower priority than the frame loop. On Linux the nice value is per thread and threads
        // inherit it when created, so the worker pools the stages start from here (TBB, lavapipe's compute
        // threads) yield to the loop and its renderer too: on a 2-core machine that keeps frames coming.
        setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
        body(*m_ctx);
        {
            std::lock_guard lock(m_mutex);
            m_end = host::nowSeconds();
        }
        m_running.store(false);
    });
}

void JobBase::join() {
    if (m_thread.joinable()) m_thread.join();
}

void JobBase::cancel() {
    if (m_ctx && m_running.load()) m_ctx->cancel();
}

JobProgress JobBase::progress() const {
    std::lock_guard lock(m_mutex);
    return m_progress;
}

std::vector<host::StageTiming> JobBase::timings() const {
    if (!m_ctx) return {};
    return m_ctx->timings();
}

std::vector<std::string> JobBase::logTail(size_t n) const {
    std::lock_guard lock(m_mutex);
    size_t from = m_log.size() > n ? m_log.size() - n : 0;
    return {m_log.begin() + static_cast<std::ptrdiff_t>(from), m_log.end()};
}

double JobBase::elapsedSeconds() const {
    std::lock_guard lock(m_mutex);
    if (m_start == 0) return 0;
    return (m_end > 0 ? m_end : host::nowSeconds()) - m_start;
}

} // namespace ui
