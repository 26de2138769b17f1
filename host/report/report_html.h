#pragma once
// The walk report: DIR/report.html, self-contained (inline style, no scripts, no network) and readable offline, with
// its pictures in DIR/images/ and links to every file the stages wrote.

#include "core/context.h"
#include "core/result.h"
#include "gait/gait.h"
#include "model/environment_model.h"
#include "navgraph/navgraph.h"
#include "route/route.h"
#include "walk/walk.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace host {

/// Text made safe inside HTML or XML (element text and quoted attribute values): < > & " as entities.
std::string escapeMarkup(const std::string& s);

struct ReportData {
    std::string title = "walkscan report";
    std::string scene;                ///< scan files or the built-in scene's name
    std::string subject;              ///< the subject / reference clip
    std::string device;               ///< the device that built the model
    std::vector<StageTiming> timings; ///< the per-stage table
    const EnvironmentModel* model = nullptr;
    const NavGraph* graph = nullptr;
    const RouteResult* route = nullptr;
    const WalkResult* walk = nullptr;
    const GaitReference* reference = nullptr;
    nlohmann::json metrics;         ///< metrics.json as written
    std::vector<std::string> files; ///< files beside the report, relative to its folder
    std::vector<std::string> notes; ///< free lines (sources cited, warnings)
    /// The job's further walks (e.g. the demo's stairs up and down): a name, their folder and metrics.json each,
    /// shown as a table with the steps counted by mode.
    struct OtherWalk {
        std::string name, folder;
        nlohmann::json metrics;
    };
    std::vector<OtherWalk> otherWalks;
    /// The accessibility audit's HTML (host::auditHtmlSection, its images beside the report); empty: none.
    std::string auditSection;
};

/// Writes report.html and images/*.png into `dir`. Returns the image files written (relative to dir).
Result<std::vector<std::string>> writeReport(Context& ctx, const ReportData& data, const std::filesystem::path& dir);

} // namespace host
