#include "ui/view/playback.h"

#include <algorithm>
#include <cmath>

namespace ui {

void Playback::reset(double duration, double frameTime) {
    m_duration = std::max(0.0, duration);
    m_frameTime = std::max(0.0, frameTime);
    m_time = 0;
    m_playing = true;
}

void Playback::setSpeed(double s) {
    m_speed = std::clamp(std::isfinite(s) ? s : 1.0, 1.0 / 16, 16.0);
}

void Playback::advance(double dt) {
    if (!m_playing || !(dt > 0)) return;
    m_time += dt * m_speed;
    if (m_time >= m_duration) {
        if (m_loop && m_duration > 0) {
            m_time = std::fmod(m_time, m_duration);
        } else {
            m_time = m_duration;
            m_playing = false;
        }
    }
}

void Playback::seek(double t) {
    m_time = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, m_duration);
}

size_t Playback::frameCount() const {
    if (m_frameTime <= 0) return 0;
    return static_cast<size_t>(std::llround(m_duration / m_frameTime)) + 1;
}

size_t Playback::frameIndex() const {
    const size_t n = frameCount();
    if (n == 0) return 0;
    return std::min(n - 1, static_cast<size_t>(std::llround(m_time / m_frameTime)));
}

} // namespace ui
