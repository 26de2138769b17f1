#pragma once
// What the parts of the layered height field share (layer_field.cpp builds it from the passes): the column index and
// the walk points by column, and the passes themselves, in the order buildLayerField runs them. The passes over the
// walk spans are in layer_field_spans.cpp (steps 1-3), the ones that flag and cut them in layer_field_checks.cpp (steps
// 4-6). Internal to host/navgraph.

#include "navgraph/hole_fills.h"
#include "navgraph/layer_field.h"

#include "core/context.h"
#include "core/result.h"
#include "model/environment_model.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>
#include <vector>

namespace host::navgraph_detail {

/// The column of a point off the grid (ColumnIndex), and an empty slot.
inline constexpr uint32_t OUTSIDE = std::numeric_limits<uint32_t>::max();

/// The column of a point on the grid, or OUTSIDE: the one conversion of local metres to columns.
struct ColumnIndex {
    float invCell = 0, loX = 0, loY = 0;
    int nx = 0, ny = 0;
    uint32_t operator()(const glm::vec3& p) const {
        float fx = (p.x - loX) * invCell, fy = (p.y - loY) * invCell;
        if (!(fx >= 0 && fy >= 0 && fx < float(nx) && fy < float(ny))) return OUTSIDE;
        return uint32_t(fy) * uint32_t(nx) + uint32_t(fx);
    }
};

/// The walk points by column: the points of column c are ids[start[c]] .. ids[start[c + 1] - 1].
struct ColumnPoints {
    std::vector<uint32_t> start; ///< columns + 1
    std::vector<uint32_t> ids;
};

// layer_field_spans.cpp
Status sizeGrid(const EnvironmentModel& m, double cell, LayerField& f);
Result<ColumnPoints> binWalkPoints(Context& ctx, const EnvironmentModel& m, const ColumnIndex& columnOf,
                                   size_t columns);
RawSpans clusterWalkSpans(const EnvironmentModel& m, const ColumnPoints& cp, size_t columns, float mergeTol);
void measureSurfaceRuns(RawSpans& raw, size_t nx, size_t ny, float mergeTol);
Status assembleSpans(const RawSpans& raw, HoleFills& fills, LayerField& f);

// layer_field_checks.cpp
void markObstacles(const EnvironmentModel& m, const ColumnIndex& columnOf, float step, float highStep, float body,
                   LayerField& f);
void markFloorGaps(const EnvironmentModel& m, const ColumnIndex& columnOf, float step, float body, LayerField& f);
void linkSpans(float step, LayerField& f);
void checkGradients(LayerField& f);
void cutRampSides(float barrierMin, LayerField& f);
void closeEnclosedGaps(double maxHoleWidth, LayerField& f);

} // namespace host::navgraph_detail
