#pragma once
// The environment model on disk: a folder with points.ply (down-sampled points, normals, labels, surface ids),
// grid.vdb (the occupied voxels), model.json (parameters, origin, versions, per-stage timings, surfaces). Stages built
// later (the navigation graph) add their own files to the same folder. Loading gives the same model.

#include "core/result.h"
#include "model/environment_model.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace host {

/// Writes more files into a model folder being written (`folder` is the temporary folder), given the content id the
/// model gets (model.json "content_id"); used to write the navigation graph with the model.
using ModelFolderFiles = std::function<Status(const std::filesystem::path& folder, const std::string& contentId)>;

/// Writes the model folder whole: everything goes into a temporary sibling folder, which then replaces `dir`, so a
/// folder never mixes two models and a failed save leaves the old folder as it was (and no temporary files). `extra`
/// is merged into model.json (e.g. timings, versions); `more` adds files (the graph) before the folder is renamed.
/// BadInput: `dir` cannot be a model folder (see checkModelFolder). Runtime: a write failed (disk full).
Status saveModel(const EnvironmentModel& model, const std::filesystem::path& dir, const nlohmann::json& extra = {},
                 const ModelFolderFiles& more = {});

/// saveModel in two steps, so that the largest files are written while the caller goes on working (the navigation
/// graph is built): begin() checks the folder as saveModel does, creates the temporary sibling folder and starts
/// writing points.ply and grid.vdb into it in the background; finish() waits for them, adds model.json and `more`
/// and renames the folder into place. The folder still appears whole or not at all: a failed finish, or a write
/// abandoned without one (the destructor: an error or a cancellation in the caller's work), waits for the background
/// writes and removes the temporary folder, leaving the old folder as it was.
class ModelFolderWrite {
  public:
    /// `model` is read by the background writes: it must not change until finish() returns or the destructor runs.
    /// Errors as saveModel's before anything is written (the folder, the model's per-point arrays).
    static Result<std::unique_ptr<ModelFolderWrite>> begin(std::shared_ptr<const EnvironmentModel> model,
                                                           const std::filesystem::path& dir);
    /// Waits for points.ply and grid.vdb, writes model.json (`extra` merged into it) and `more`, then renames the
    /// folder into place. Errors as saveModel's; called once.
    Status finish(const nlohmann::json& extra = {}, const ModelFolderFiles& more = {});
    ~ModelFolderWrite();
    ModelFolderWrite(const ModelFolderWrite&) = delete;
    ModelFolderWrite& operator=(const ModelFolderWrite&) = delete;

  private:
    struct Impl;
    explicit ModelFolderWrite(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> m_impl;
};

/// Whether `dir` can be written as a model folder, checked without writing anything (run it before long work):
/// the first existing folder on its path must be writable, and an existing `dir` must be empty or hold only model
/// files (points.ply, grid.vdb, model.json, graph.bin, graph.json), since saveModel replaces it. BadInput otherwise.
Status checkModelFolder(const std::filesystem::path& dir);

/// The content id of points.ply's bytes (a 64-bit FNV-1a hash, as "fnv1a64:<16 hex digits>").
std::string contentIdOf(const uint8_t* data, size_t size);

/// Reads a folder written by saveModel. Errors name the folder and the file at fault. Without `withVoxels` grid.vdb
/// is not read and the model's `voxels` stay empty (a user that needs only the points: the audit).
Result<EnvironmentModel> loadModel(const std::filesystem::path& dir, bool withVoxels = true);

/// model.json of a model folder, as written.
Result<nlohmann::json> loadModelJson(const std::filesystem::path& dir);

} // namespace host
