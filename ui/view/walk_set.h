#pragma once
// Several walks played together: walk folders (as `walkscan walk` and `walkscan batch` write them) read back into
// DHM motions, each drawn as its own coloured digital human on one clock. Pure (no window): the app advances the
// clock and uploads the shapes.

#include "core/result.h"
#include "dhm/dhm.h"
#include "ui/render/scene_layers.h"

#include <filesystem>
#include <string>
#include <vector>

namespace ui {

/// One walk folder's motion: world coordinates (as motion.bvh holds them), frames at motion.frameTime.
struct LoadedWalk {
    std::string name; ///< the folder's name
    host::DhmMotion motion;
};

/// Reads DIR/motion.bvh back into the DHM's motion (host::dhmMotionFromClip). BadInput naming the file: no
/// motion.bvh, a file that does not read, a skeleton that is not the DHM's, or a motion without frames.
host::Result<LoadedWalk> loadWalkFolder(const std::filesystem::path& dir);

/// True when `dir` looks like a walk folder: it holds motion.bvh and is not a model folder (no model.json).
bool isWalkFolder(const std::filesystem::path& dir);

class WalkSet {
  public:
    void add(LoadedWalk walk) { m_walks.push_back(std::move(walk)); }
    void clear() { m_walks.clear(); }
    bool empty() const { return m_walks.empty(); }
    size_t size() const { return m_walks.size(); }
    const std::vector<LoadedWalk>& walks() const { return m_walks; }
    /// The longest walk's duration, seconds: the shared clock runs over it.
    double duration() const;
    /// The frame walk `i` shows at time `t` seconds (nearest; a walk that has ended stands at its last frame).
    size_t frameAt(size_t i, double t) const;
    /// The colour of walk `i` (a fixed palette, repeating).
    static uint32_t colour(size_t i);
    /// Every walk's capsules at time `t`; `shift` (world → render-local) is added to every position.
    void appendShapes(double t, const glm::dvec3& shift, ShapeSet& out) const;
    /// The pelvis positions' world bounds over all frames; false when empty.
    bool bounds(glm::dvec3& lo, glm::dvec3& hi) const;

  private:
    std::vector<LoadedWalk> m_walks;
};

} // namespace ui
