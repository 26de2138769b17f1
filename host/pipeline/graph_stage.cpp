// Graph stage: the navigation graph on a model, with its thresholds checked against each other first.
#include "pipeline/pipeline.h"

#include "navgraph/graph_io.h"

#include <cmath>
#include <sstream>

namespace host {

namespace {
std::string metres(double v) {
    std::ostringstream os;
    os << v << " m";
    return os.str();
}
} // namespace

Status checkGraphConfig(const NavGraphConfig& c) {
    auto bad = [](const std::string& what) { return Error::badInput("navigation graph: " + what); };
    for (double v : {c.stepHeight, c.bodyHeight, c.barrierMinHeight, c.stairRiserMin})
        if (!std::isfinite(v) || v <= 0)
            return bad("step height, body height, barrier height and stair riser height must be positive numbers");
    // The one place the thresholds meet: refuse, never lower one to fit (a lowered stair riser makes every kerb a
    // stair for the route's avoid-stairs preference and the wheelchair profile).
    if (c.stepHeight < c.stairRiserMin)
        return bad(
            "step height " + metres(c.stepHeight) + " is below the stair riser height " + metres(c.stairRiserMin) +
            " (a step at least that high is a stair); give a step height of at least " + metres(c.stairRiserMin));
    if (c.barrierMinHeight >= c.stepHeight)
        return bad("barrier height " + metres(c.barrierMinHeight) + " is not below the step height " +
                   metres(c.stepHeight) + "; give a larger step height");
    if (c.barrierMinHeight > c.stairRiserMin)
        return bad("barrier height " + metres(c.barrierMinHeight) + " is above the stair riser height " +
                   metres(c.stairRiserMin));
    if (c.stepHeight >= c.bodyHeight)
        return bad("step height " + metres(c.stepHeight) + " is not below the body height " + metres(c.bodyHeight) +
                   ": a step that high would climb a storey");
    return Ok{};
}

Result<std::shared_ptr<const NavGraph>> runGraphStage(Context& ctx, const NavGraphConfig& cfg,
                                                      const EnvironmentModel& model) {
    WS_TRY(checkGraphConfig(cfg));
    ScopedTimer t(ctx, "graph");
    auto g = buildNavGraph(ctx, cfg, model);
    if (!g) return g.error();
    return std::shared_ptr<const NavGraph>(std::make_shared<NavGraph>(std::move(*g)));
}

Result<std::shared_ptr<const NavGraph>> loadGraphFiles(const std::filesystem::path& dir) {
    auto g = loadNavGraph(dir);
    if (!g) return g.error();
    return std::shared_ptr<const NavGraph>(std::make_shared<NavGraph>(std::move(*g)));
}

Status writeGraphFiles(const NavGraph& graph, const std::filesystem::path& dir) {
    return saveNavGraph(graph, dir);
}

} // namespace host
