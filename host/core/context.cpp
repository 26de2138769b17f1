#include "core/context.h"

namespace host {

void Context::log(LogLevel level, std::string_view message) const {
    if (m_log) m_log(level, message);
}

void Context::progress(std::string_view stage, double fraction) const {
    if (m_progress) m_progress(stage, fraction < 0 ? 0 : (fraction > 1 ? 1 : fraction));
}

void Context::addTiming(std::string stage, double seconds) {
    std::lock_guard lock(m_mutex);
    m_timings.push_back({std::move(stage), seconds});
}

std::vector<StageTiming> Context::timings() const {
    std::lock_guard lock(m_mutex);
    return m_timings;
}

double Context::totalSeconds() const {
    std::lock_guard lock(m_mutex);
    double total = 0;
    for (const auto& t : m_timings)
        if (!t.isPhase()) total += t.seconds;
    return total;
}

double ScopedTimer::stop() {
    if (m_seconds < 0) {
        m_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        m_ctx->addTiming(m_stage, m_seconds);
    }
    return m_seconds;
}

double nowSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

} // namespace host
