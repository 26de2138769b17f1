// The environment model of a built-in scene (scenes/, simulated laser scanner) against the scene's truth: walk-point
// F1 on floors and stair treads, walls and ceilings excluded, table tops separate surfaces, normal error.
#include "model/model_build.h"

#include "core/context.h"
#include "scenes/scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>

namespace {

using scenes::SurfaceClass;

struct Evaluated {
    host::ModelBuild build;
    std::vector<SurfaceClass> cls; ///< majority true class per voxel
    std::vector<glm::vec3> truthN; ///< mean true normal per voxel (unit, may be 0)
};

const Evaluated& officeModel() {
    static const Evaluated e = [] {
        Evaluated out;
        host::Context ctx;
        auto scene = scenes::loadPreset(ctx, "office-small");
        EXPECT_TRUE(scene.ok()) << scene.error().message;
        scenes::ScanConfig sc;
        sc.targetPoints = 1'500'000; // about 150 points/m² of surface: dense enough for 7 cm voxels
        auto scan = scenes::scanScene(ctx, sc, *scene);
        EXPECT_TRUE(scan.ok()) << scan.error().message;
        host::ModelConfig cfg;
        cfg.grid.voxelSize = 0.07;
        cfg.device = host::Device::Cpu;
        auto built = host::buildEnvironmentModel(ctx, cfg, scan->cloud);
        EXPECT_TRUE(built.ok()) << built.error().message;
        out.build = std::move(built).value();
        const auto& g = out.build.grid;
        const auto& cloud = scan->cloud;
        out.cls.resize(g.voxelCount());
        out.truthN.assign(g.voxelCount(), glm::vec3(0.f));
        for (size_t v = 0; v < g.voxelCount(); ++v) {
            std::map<uint16_t, int> votes;
            for (uint32_t k = g.voxelStart[v]; k < g.voxelStart[v + 1]; ++k) ++votes[cloud.label[g.pointOrder[k]]];
            const uint16_t major = std::max_element(votes.begin(), votes.end(), [](auto& a, auto& b) {
                                       return a.second < b.second;
                                   })->first;
            out.cls[v] = SurfaceClass(major);
            // The true normal of a voxel is that of its majority class's points: a voxel at an edge holds two
            // surfaces, and the mean of both normals would be the normal of neither.
            glm::vec3 sum(0.f);
            for (uint32_t k = g.voxelStart[v]; k < g.voxelStart[v + 1]; ++k) {
                const uint32_t i = g.pointOrder[k];
                if (!cloud.normals.empty() && cloud.label[i] == major) sum += cloud.normals[i];
            }
            if (glm::length(sum) > 0) out.truthN[v] = glm::normalize(sum);
        }
        return out;
    }();
    return e;
}

} // namespace

TEST(ModelScenes, WalkPointsOnFloorsAndTreadsWallsAndCeilingsExcluded) {
    const auto& e = officeModel();
    const auto& m = e.build.model;
    size_t tp = 0, fp = 0, fn = 0, wallCeil = 0, wallCeilWalk = 0;
    for (size_t v = 0; v < m.size(); ++v) {
        const SurfaceClass c = e.cls[v];
        const bool pred = m.isWalk[v] != 0;
        if (c == SurfaceClass::Floor || c == SurfaceClass::StairTread) {
            tp += pred;
            fn += !pred;
        } else if (c == SurfaceClass::Wall || c == SurfaceClass::Ceiling || c == SurfaceClass::StairRiser ||
                   c == SurfaceClass::FurnitureSide || c == SurfaceClass::Column) {
            fp += pred;
        }
        if (c == SurfaceClass::Wall || c == SurfaceClass::Ceiling) {
            ++wallCeil;
            wallCeilWalk += m.surfaceId[v] >= 0;
        }
    }
    const double f1 = 2.0 * double(tp) / double(2 * tp + fp + fn);
    std::cout << "office-small: " << m.size() << " voxels, walk-point F1 on floors and treads " << f1 << " (tp " << tp
              << ", fp " << fp << ", fn " << fn << "); wall/ceiling voxels in walk surfaces " << wallCeilWalk << " of "
              << wallCeil << "\n";
    // The bound. Measured 0.9906 at 7 cm voxels (0.977 before the two-scale PCA and the distance-first plane
    // choice of the edge repair); what remains is the one-voxel band where floors meet walls, risers and furniture
    // legs (voxels holding two surfaces, labelled by their majority of points).
    EXPECT_GE(f1, 0.99);
    EXPECT_LT(double(wallCeilWalk), 0.01 * double(wallCeil));
}

TEST(ModelScenes, TableTopsAreSeparateSurfacesAndNormalsAreAccurate) {
    const auto& e = officeModel();
    const auto& m = e.build.model;
    std::map<int32_t, std::map<SurfaceClass, int>> bySurface;
    for (size_t v = 0; v < m.size(); ++v)
        if (m.surfaceId[v] >= 0) ++bySurface[m.surfaceId[v]][e.cls[v]];
    int tops = 0;
    for (auto& [id, counts] : bySurface) {
        const int top = counts[SurfaceClass::FurnitureTop], floor = counts[SurfaceClass::Floor];
        if (top > floor) {
            ++tops;
            EXPECT_LT(floor, top / 10 + 3) << "surface " << id << " mixes a table top with a floor";
        }
    }
    EXPECT_GT(tops, 0) << "the office's table tops appear as their own surfaces";
    double sum = 0;
    size_t n = 0;
    for (size_t v = 0; v < m.size(); ++v) {
        if (m.normals[v] == glm::vec3(0.f) || e.truthN[v] == glm::vec3(0.f)) continue;
        sum += std::acos(std::min(1.0, double(std::abs(glm::dot(m.normals[v], e.truthN[v]))))) * 180 / M_PI;
        ++n;
    }
    std::cout << "office-small: mean normal error " << sum / double(n) << " deg over " << n << " voxels; " << tops
              << " table-top surfaces\n";
    // The bound. Measured 1.67° here (3.30° before; 7 cm voxels, ~4.5 points per voxel, 3 mm range noise);
    // the error sits in voxels that hold two surfaces (a wall's foot, a stair nosing, a table edge).
    EXPECT_LE(sum / double(n), 3.0);
}
