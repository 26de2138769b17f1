#pragma once
// The model stage out of core (pipeline.h's runModelStage on streamed scans; host/model/out_of_core.h).

#include "model/out_of_core.h"
#include "pipeline/pipeline.h"

namespace host {

/// runModelStage on scans streamed from their files and modelled tile by tile (buildEnvironmentModelOutOfCore): the
/// same model and graph, in memory bounded by `ooc.maxMemory` rather than following the points. `report` receives the
/// read counts, `stats` the tiles; `onModel` as runModelStage's.
Result<BuiltModel> runModelStageOutOfCore(Context& ctx, const PipelineConfig& cfg, const std::vector<ScanInput>& scans,
                                          const OutOfCoreConfig& ooc, ReadReport* report = nullptr,
                                          OutOfCoreStats* stats = nullptr, ModelAccelerator* accelerator = nullptr,
                                          const ModelReadyFn& onModel = {});

/// model.json's `out_of_core` record: the bound (GB) and the tiles the build used.
nlohmann::json outOfCoreJson(const OutOfCoreConfig& ooc, const OutOfCoreStats& stats);

} // namespace host
