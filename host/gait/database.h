#pragma once
// The gait database: a folder of clips (BVH, C3D) with an optional manifest naming each clip's subject, and the
// built-in reference gait that needs no external data.
//
// Manifest (JSON):
//   { "name": "...", "subjects": [ { "id": "bandai_normal_1", "file": "bandai/dataset-2_walk_normal_001.bvh",
//       "style": "normal", "age_group": "adult", "gender": "female", "height_m": 1.68,
//       "source": "Bandai Namco Research Motion Dataset", "licence": "CC BY-NC 4.0" }, ... ] }
// "file" is relative to the clip folder; "id" and "file" are required, the rest optional (unknown: omitted or null).
// Without a manifest every .bvh and .c3d file below the folder is one subject, named after its file.

#include "core/context.h"
#include "core/result.h"
#include "dhm/retarget.h"
#include "gait/gait.h"
#include "io/clip.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace host {

struct SubjectEntry {
    std::string id;
    std::filesystem::path file;   ///< absolute or relative to the working folder; empty for the built-in gait
    std::string style;            ///< "normal", "elderly", ... (empty when unknown)
    std::string ageGroup;         ///< "adult", "child", "elderly", ... (empty when unknown)
    std::string gender;           ///< "female", "male" or empty when unknown
    std::optional<double> height; ///< metres
    std::string source;
    std::string licence;
};

struct GaitDatabase {
    std::filesystem::path folder;
    std::filesystem::path manifest; ///< empty when the folder was scanned
    std::string name;
    std::vector<SubjectEntry> subjects;
    const SubjectEntry* find(const std::string& id) const;
};

/// Opens a clip folder with `manifest` (or `folder`/manifest.json when it exists; nullopt and no such file: scan).
/// BadInput: the folder does not exist, the manifest does not parse or lacks fields (named with the entry), a listed
/// file does not exist, or the folder holds no clips.
Result<GaitDatabase> openGaitDatabase(const std::filesystem::path& folder,
                                      const std::optional<std::filesystem::path>& manifest = std::nullopt);

/// Reads a clip by its extension (.bvh, .c3d).
Result<Clip> readClip(const std::filesystem::path& path);

/// A clip turned into a gait reference: read, retargeted onto the DHM, analysed.
struct SubjectGait {
    SubjectEntry subject;
    GaitReference gait;
    RetargetReport retarget;
};
Result<SubjectGait> analyseSubject(Context& ctx, const SubjectEntry& subject, const GaitConfig& cfg = {});

struct DefaultGaitConfig {
    double height = 1.75;   ///< body height, metres
    double cadence = 110;   ///< steps per minute
    double cycles = 8;      ///< gait cycles in the clip
    double frameRate = 100; ///< frames per second
};

/// The built-in reference gait as a DHM motion (see default_gait.cpp for its sources): steady level walking along +X
/// on a floor at z = 0.
DhmMotion defaultGaitMotion(const DefaultGaitConfig& cfg = {});
/// The built-in gait analysed like any clip.
Result<GaitReference> defaultReferenceGait(Context& ctx);
/// The subject entry that stands for the built-in gait ("builtin").
SubjectEntry builtinSubject();

} // namespace host
