#pragma once
// The environment model on disk: a folder with points.ply (down-sampled points, normals, labels, surface ids),
// grid.vdb (the occupied voxels), model.json (parameters, origin, versions, per-stage timings, surfaces). Stages built
// later (the navigation graph) add their own files to the same folder. Loading gives the same model.

#include "core/result.h"
#include "model/environment_model.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace host {

/// Writes the model folder (created if missing). `extra` is merged into model.json (e.g. timings, versions).
Status saveModel(const EnvironmentModel& model, const std::filesystem::path& dir, const nlohmann::json& extra = {});

/// Reads a folder written by saveModel. Errors name the folder and the file at fault.
Result<EnvironmentModel> loadModel(const std::filesystem::path& dir);

/// model.json of a model folder, as written.
Result<nlohmann::json> loadModelJson(const std::filesystem::path& dir);

} // namespace host
