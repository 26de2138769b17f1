#pragma once
// The small model the model-folder harness keeps its grid.vdb from, and the seed tool writes as a seed: four points
// of 0.1 m voxels in a row, walk surface, no surfaces.

#include "model/environment_model.h"

namespace fuzzsupport {

inline host::EnvironmentModel tinyModel() {
    host::EnvironmentModel m;
    m.voxelSize = 0.1;
    for (int i = 0; i < 4; ++i) {
        m.points.push_back({0.05f + 0.1f * float(i), 0.05f, 0.05f});
        m.voxels.push_back({i, 0, 0});
        m.normals.push_back({0.f, 0.f, 1.f});
        m.isWalk.push_back(1);
        m.surfaceId.push_back(-1);
    }
    m.normalRadius = m.normalWideRadius = 0.3;
    m.device = "cpu";
    return m;
}

} // namespace fuzzsupport
