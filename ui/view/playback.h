#pragma once
// The walk's playback clock: play, pause, speed and a scrubber over a motion of `duration` seconds. Pure; the app
// advances it by each frame's wall-clock time, so playback speed does not depend on the frame rate.

#include <cstddef>

namespace ui {

class Playback {
  public:
    /// A new motion: time 0, playing.
    void reset(double duration, double frameTime);
    void play() { m_playing = true; }
    void pause() { m_playing = false; }
    bool isPlaying() const { return m_playing; }
    /// Playback speed factor, clamped to [1/16, 16].
    void setSpeed(double s);
    double speed() const { return m_speed; }
    /// Advances by `dt` wall-clock seconds; stops (paused) at the end unless looping.
    void advance(double dt);
    /// Jumps to `t` seconds, clamped to [0, duration].
    void seek(double t);
    void setLooping(bool loop) { m_loop = loop; }
    bool isLooping() const { return m_loop; }

    double time() const { return m_time; }
    double duration() const { return m_duration; }
    bool atEnd() const { return m_time >= m_duration; }
    /// The frame shown at the current time (nearest), in [0, frameCount - 1]; 0 without a motion.
    size_t frameIndex() const;
    size_t frameCount() const;

  private:
    double m_duration = 0, m_frameTime = 0, m_time = 0, m_speed = 1;
    bool m_playing = false, m_loop = false;
};

} // namespace ui
