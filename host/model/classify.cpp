// Stage "classify": walk-surface points are those whose oriented normal lies within ε of +Z.
#include "model/model_build.h"

#include "core/context.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace host {

Result<std::vector<uint8_t>> classifyWalk(Context& ctx, const ClassifyConfig& cfg, const std::vector<glm::vec3>& normals) {
    ScopedTimer timer(ctx, "classify");
    if (!(cfg.maxSlopeDeg > 0 && cfg.maxSlopeDeg < 90))
        return Error::badInput("--max-slope " + std::to_string(cfg.maxSlopeDeg) + ": the slope limit must lie in (0, 90) degrees");
    const float cosMax = float(std::cos(cfg.maxSlopeDeg * M_PI / 180.0));
    std::vector<uint8_t> out(normals.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, normals.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) out[i] = normals[i].z > cosMax ? 1 : 0;  // (0,0,0) is never walk
    });
    ctx.progress("classify", 1.0);
    return out;
}

} // namespace host
