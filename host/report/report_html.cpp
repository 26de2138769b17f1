#include "report/report_html.h"

#include "report/views.h"
#include "walk/stair_peaks.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace host {

std::string escapeMarkup(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '&':
            out += "&amp;";
            break;
        case '"':
            out += "&quot;";
            break;
        default:
            out += c;
        }
    }
    return out;
}

namespace {

/// A figure, or "not measured" where it is not finite (a JSON null read by figureOf).
std::string fmt(double v, int decimals = 3) {
    if (!std::isfinite(v)) return "not measured";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

/// o[key] as a number: NaN where it is null (not measured) or missing, so that fmt says so and maxima skip it.
double figureOf(const nlohmann::json& o, const char* key) {
    const auto it = o.find(key);
    return it != o.end() && it->is_number() ? it->get<double>() : std::nan("");
}

/// The larger figure; a figure not measured (NaN) leaves the other.
double maxFigure(double a, double b) {
    return std::isnan(a) ? b : std::isnan(b) ? a : std::max(a, b);
}

std::string jsonCell(const nlohmann::json& v) {
    if (v.is_null()) return "not measured";
    if (v.is_number_float()) return fmt(v.get<double>(), 3);
    if (v.is_string()) return escapeMarkup(v.get<std::string>());
    if (v.is_array() && v.size() > 8) return escapeMarkup(std::to_string(v.size()) + " values");
    return escapeMarkup(v.dump());
}

const char* STYLE = R"(body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:24px;color:#222;max-width:1500px}
h1{font-size:24px}h2{font-size:19px;margin-top:30px;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f0f0f0}td.l,th.l{text-align:left}img{max-width:100%;border:1px solid #ddd;margin:4px}
.grid{display:flex;flex-wrap:wrap}.note{color:#555;font-size:13px})";

/// The report's pictures in dir/images: the top view, the DHM side views, the joint-angle plots.
struct Pictures {
    std::vector<std::string> all, dhm, plots; ///< relative to the report's folder
};

// The joint-angle plots over the step phase, split by step mode: a walk of level steps only gets the six plots of
// the leading hip, knee and ankle per leading side against the reference clip; a walk with stair or ramp steps gets
// them for its level steps, then per other mode the leading leg's three (the side with more such steps), with the
// level clip dashed for comparison.
template <class Save>
Status writeJointPlots(const WalkResult& walk, const GaitReference& reference, Save& save, Pictures& pics) {
    std::map<StepMode, std::array<int, 2>> counts; // steps per mode and leading side
    for (const WalkStep& st : walk.steps) counts[st.mode][st.leading == Side::Left ? 0 : 1]++;
    const bool mixed = counts.size() > 1 || (counts.size() == 1 && counts.begin()->first != StepMode::Level);
    struct Joint {
        DhmDof left, right;
        const char* name;
    };
    const Joint joints[] = {{DhmDof::HipLFlexion, DhmDof::HipRFlexion, "hip flexion"},
                            {DhmDof::KneeLFlexion, DhmDof::KneeRFlexion, "knee flexion"},
                            {DhmDof::AnkleLDorsiflexion, DhmDof::AnkleRDorsiflexion, "ankle dorsiflexion"}};
    for (const auto& [mode, n] : counts) {
        const auto curves = walkStepCurves(walk, 101, mixed ? std::optional<StepMode>(mode) : std::nullopt);
        const std::string modeName = stepModeName(mode);
        const std::string suffix = mixed ? ", " + modeName + " steps" : "";
        for (int lead = 0; lead < 2; ++lead) {
            if (n[size_t(lead)] == 0) continue;
            // Level steps: both leading sides against the clip; another mode: the side with more steps.
            if (mode != StepMode::Level && n[size_t(lead)] < n[size_t(1 - lead)]) continue;
            if (mode != StepMode::Level && lead == 1 && n[0] == n[1]) continue;
            const char* sideName = lead == 0 ? "left" : "right";
            for (const Joint& j : joints) {
                const DhmDof dof = lead == 0 ? j.left : j.right;
                const auto& dhm = curves[size_t(lead)][size_t(dof)];
                const auto& ref = reference.stepCurves[size_t(lead)][size_t(dof)];
                if (dhm.mean.empty()) continue;
                const std::string title = std::string(sideName) + " " + j.name + " (" + sideName + " foot leading" +
                                          suffix + ", " + std::to_string(n[size_t(lead)]) + " steps)";
                const std::string name =
                    std::string("angle_") + dhmDofInfo(dof).name + (mixed ? "_" + modeName : std::string()) + ".png";
                WS_TRY(save(renderJointPlot(title, dhm, ref,
                                            mode == StepMode::Level ? "reference clip" : "reference clip (level)"),
                            name));
                pics.plots.push_back("images/" + name);
            }
        }
    }
    return Ok{};
}

Result<Pictures> writePictures(Context& ctx, const ReportData& d, const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir / "images", ec);
    if (ec) return Error::runtime("report: cannot create " + (dir / "images").string() + ": " + ec.message());
    Pictures pics;
    auto save = [&](const Image& img, const std::string& name) -> Status {
        WS_TRY(writePng(img, dir / "images" / name));
        pics.all.push_back("images/" + name);
        return Ok{};
    };
    if (d.model) {
        WS_TRY(save(renderTopView(TopViewConfig{}, *d.model, d.graph, d.route, d.walk), "top_view.png"));
        ctx.progress("report", 0.3);
    }
    if (d.walk && d.model && !d.walk->motion.frames.empty()) {
        const size_t n = d.walk->motion.frames.size();
        for (int k = 0; k < 4; ++k) {
            const size_t frame =
                std::min(n - 1, static_cast<size_t>((static_cast<double>(k) + 0.5) / 4.0 * static_cast<double>(n)));
            const std::string name = "dhm_" + std::to_string(k + 1) + ".png";
            WS_TRY(save(renderDhmSideView(*d.walk, *d.model, frame), name));
            pics.dhm.push_back("images/" + name);
        }
    }
    ctx.progress("report", 0.6);
    if (d.walk && d.reference) WS_TRY(writeJointPlots(*d.walk, *d.reference, save, pics));
    ctx.progress("report", 0.9);
    return pics;
}

/// The walk's metrics, its steps by mode and the job's other walks.
void writeWalkTables(std::ostringstream& h, const ReportData& d) {
    if (!d.metrics.is_null()) {
        h << "<h2>Metrics</h2>\n<table><tr><th class=l>metric</th><th>value</th></tr>\n";
        for (auto& [k, v] : d.metrics.items()) {
            if (v.is_object() || (v.is_array() && !v.empty() && v[0].is_object())) continue;
            h << "<tr><td class=l>" << escapeMarkup(k) << "</td><td>" << jsonCell(v) << "</td></tr>\n";
        }
        h << "</table>\n";
        if (d.metrics.contains("joint_differences_to_clip") && d.metrics["joint_differences_to_clip"].is_object()) {
            h << "<h3>Joint-angle differences to the reference clip</h3>\n<table><tr><th class=l>DOF</th><th>max "
                 "(deg)</th><th>RMS (deg)</th></tr>\n";
            for (auto& [dof, j] : d.metrics["joint_differences_to_clip"].items())
                h << "<tr><td class=l>" << escapeMarkup(dof) << "</td><td>" << fmt(j.value("max_deg", 0.0), 2)
                  << "</td><td>" << fmt(j.value("rms_deg", 0.0), 2) << "</td></tr>\n";
            h << "</table>\n";
        }
    }
    if (!d.metrics.is_null() && d.metrics.contains("per_step") && d.metrics["per_step"].is_array()) {
        // Steps by mode: level, stairs up and down, ramps, with the feet's worst contact figures in each.
        std::map<std::string, std::array<double, 4>> modes; // count, slip, penetration, float (mm)
        for (const auto& s : d.metrics["per_step"]) {
            auto& m = modes[s.value("mode", std::string("level"))];
            if (m[0] == 0) m = {0, std::nan(""), std::nan(""), std::nan("")}; // none measured yet
            m[0] += 1;
            m[1] = maxFigure(m[1], figureOf(s, "slip_mm"));
            m[2] = maxFigure(m[2], figureOf(s, "penetration_mm"));
            m[3] = maxFigure(m[3], figureOf(s, "float_mm"));
        }
        h << "<h3>Steps by mode</h3>\n<table><tr><th class=l>mode</th><th>steps</th><th>max slip (mm)</th><th>max "
             "penetration (mm)</th><th>max float (mm)</th></tr>\n";
        for (const auto& [mode, m] : modes)
            h << "<tr><td class=l>" << escapeMarkup(mode) << "</td><td>" << fmt(m[0], 0) << "</td><td>" << fmt(m[1], 1)
              << "</td><td>" << fmt(m[2], 1) << "</td><td>" << fmt(m[3], 1) << "</td></tr>\n";
        h << "</table>\n";
    }
    if (!d.otherWalks.empty()) {
        h << "<h2>Other walks</h2>\n<table><tr><th class=l>walk</th><th>reached goal</th><th>steps</th><th>level</th>"
             "<th>stairs up</th><th>stairs down</th><th>ramp</th><th>max penetration (mm)</th><th>max float (mm)</th>"
             "<th>max slip (mm)</th><th class=l>files</th></tr>\n";
        for (const auto& w : d.otherWalks) {
            std::map<std::string, int> count;
            if (w.metrics.contains("per_step"))
                for (const auto& s : w.metrics["per_step"]) count[s.value("mode", std::string("level"))]++;
            h << "<tr><td class=l>" << escapeMarkup(w.name) << "</td><td>"
              << (w.metrics.value("reached_goal", false) ? "yes"
                                                         : "no: " + escapeMarkup(w.metrics.value("stop_reason", "")))
              << "</td><td>" << w.metrics.value("steps", 0) << "</td><td>" << count["level"] << "</td><td>"
              << count["stairs_up"] << "</td><td>" << count["stairs_down"] << "</td><td>"
              << count["ramp_up"] + count["ramp_down"] << "</td><td>" << fmt(figureOf(w.metrics, "penetration_mm"), 1)
              << "</td><td>" << fmt(figureOf(w.metrics, "float_mm"), 1) << "</td><td>"
              << fmt(figureOf(w.metrics, "foot_slip_mm"), 1) << "</td><td class=l><a href=\"" << escapeMarkup(w.folder)
              << "/metrics.json\">" << escapeMarkup(w.folder) << "/</a></td></tr>\n";
        }
        h << "</table>\n";
    }
}

/// Each walk's stair peaks (metrics.json `stair_peaks`) against Camargo et al. (2021)'s healthy adults, mean ± 2.5 SD:
/// one row per walk and stair mode with at least the steps the peaks need.
void writeStairPeaks(std::ostringstream& h, const ReportData& d) {
    std::vector<std::pair<std::string, const nlohmann::json*>> walks;
    if (!d.metrics.is_null()) walks.emplace_back("the route", &d.metrics);
    for (const auto& w : d.otherWalks) walks.emplace_back(w.name, &w.metrics);
    std::ostringstream rows;
    for (const auto& [name, m] : walks) {
        if (!m->contains("stair_peaks") || !(*m)["stair_peaks"].is_object()) continue;
        for (const auto mode : {StepMode::StairsUp, StepMode::StairsDown}) {
            const char* key = mode == StepMode::StairsUp ? "ascent" : "descent";
            const nlohmann::json& p = (*m)["stair_peaks"].value(key, nlohmann::json());
            if (!p.is_object()) continue;
            const StairNorms& c = camargoStairNorms(mode);
            auto cell = [&](const char* k, const StairNorm& n) {
                const double v = figureOf(p, k);
                const bool in = std::isfinite(v) && withinStairNorm(v, n);
                rows << "<td>" << fmt(v, 1) << (in ? "" : " (outside)") << "</td>";
            };
            rows << "<tr><td class=l>" << escapeMarkup(name) << "</td><td class=l>" << key << "</td><td>"
                 << p.value("steps", 0) << "</td>";
            cell("hip_flexion_max_deg", c.hipMax);
            cell("knee_flexion_max_deg", c.kneeMax);
            cell("ankle_plantar_min_deg", c.ankleMin);
            cell("ankle_dorsi_max_deg", c.ankleMax);
            rows << "</tr>\n";
        }
    }
    if (rows.str().empty()) return;
    h << "<h3>Stair kinematics against healthy adults</h3>\n<p class=note>Peak sagittal angles (degrees) over each "
         "flight's middle steps, from the joint positions of motion.bvh, against Camargo et al. (2021), mean ± 2.5 "
         "SD.</p>\n<table><tr><th class=l>walk</th><th class=l>mode</th><th>steps</th><th>hip flexion max</th><th>knee "
         "flexion max</th><th>ankle plantarflexion min</th><th>ankle dorsiflexion max</th></tr>\n"
      << rows.str() << "</table>\n";
}

/// The graph's barriers and the route's candidate paths.
void writeGraphTables(std::ostringstream& h, const ReportData& d) {
    if (d.graph) {
        h << "<h2>Barriers</h2>\n";
        if (d.graph->barriers.empty())
            h << "<p>None found.</p>\n";
        else {
            h << "<table><tr><th class=l>kind</th><th>x</th><th>y</th><th>z</th><th>height, width or slope</th>"
                 "<th>edges</th></tr>\n";
            const glm::dvec3 o = d.model ? d.model->origin : glm::dvec3(0);
            for (const auto& b : d.graph->barriers) {
                std::string value =
                    b.kind == BarrierKind::SteepSlope
                        ? fmt(static_cast<double>(b.value) * 180 / 3.14159265358979323846, 1) + " deg"
                        : fmt(static_cast<double>(b.value) * (b.kind == BarrierKind::NarrowPassage ? 1 : 1000),
                              b.kind == BarrierKind::NarrowPassage ? 2 : 0) +
                              (b.kind == BarrierKind::NarrowPassage ? " m wide" : " mm high");
                h << "<tr><td class=l>" << barrierKindName(b.kind) << "</td><td>"
                  << fmt(static_cast<double>(b.position.x) + o.x, 2) << "</td><td>"
                  << fmt(static_cast<double>(b.position.y) + o.y, 2) << "</td><td>"
                  << fmt(static_cast<double>(b.position.z) + o.z, 2) << "</td><td>" << value << "</td><td>"
                  << b.edges.size() << "</td></tr>\n";
            }
            h << "</table>\n";
        }
    }
    if (d.route) {
        h << "<h2>Paths</h2>\n";
        if (!d.route->reachable)
            h << "<p><b>Not reachable:</b> " << escapeMarkup(d.route->reason) << "</p>\n";
        else {
            h << "<table><tr><th class=l>path</th><th>length (m)</th><th>turns (rad)</th><th>stairs (m)</th>"
                 "<th>barriers</th><th>narrowest (m)</th><th>cost</th></tr>\n";
            for (size_t i = 0; i < d.route->paths.size(); ++i) {
                const auto& p = d.route->paths[i];
                h << "<tr><td class=l>" << (i == 0 ? "chosen" : "alternative " + std::to_string(i)) << "</td><td>"
                  << fmt(p.terms.length, 2) << "</td><td>" << fmt(p.terms.turns, 2) << "</td><td>"
                  << fmt(p.terms.stairs, 2) << "</td><td>" << p.barriers.size() << "</td><td>" << fmt(p.minWidth, 2)
                  << "</td><td>" << fmt(p.cost, 3) << "</td></tr>\n";
            }
            h << "</table>\n";
        }
    }
}

} // namespace

Result<std::vector<std::string>> writeReport(Context& ctx, const ReportData& d, const std::filesystem::path& dir) {
    // 1. Pictures.
    auto pics = writePictures(ctx, d, dir);
    if (!pics) return pics.error();
    const std::vector<std::string>& dhmImages = pics->dhm;
    const std::vector<std::string>& plotImages = pics->plots;
    std::vector<std::string> images = pics->all;

    // 2. The page.
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << escapeMarkup(d.title)
      << "</title>\n<style>" << STYLE << "</style></head><body>\n";
    h << "<h1>" << escapeMarkup(d.title) << "</h1>\n<p>Scene: <b>" << escapeMarkup(d.scene) << "</b>. Subject: <b>"
      << escapeMarkup(d.subject) << "</b>. Model built on: <b>" << escapeMarkup(d.device) << "</b>.</p>\n";

    h << "<h2>Stage timings</h2>\n<table><tr><th class=l>stage</th><th>seconds</th><th>share</th></tr>\n";
    double total = 0;
    for (const auto& t : d.timings)
        if (!t.isPhase()) total += t.seconds; // a phase is inside its stage's time
    for (const auto& t : d.timings)
        h << "<tr><td class=l>" << escapeMarkup(t.stage) << "</td><td>" << fmt(t.seconds, 4) << "</td><td>"
          << fmt(total > 0 ? 100 * t.seconds / total : 0, 1) << " %</td></tr>\n";
    h << "<tr><th class=l>total</th><th>" << fmt(total, 4) << "</th><th></th></tr></table>\n";

    if (d.model) {
        h << "<h2>Top view</h2>\n<p class=note>Walk surfaces coloured by id; other points grey (darker is higher); "
             "graph cylinders and edges in blue (stairs purple); barriers red rings; alternative paths thin and "
             "coloured; the chosen trajectory black; start green, goal red; footprints left blue, right orange, on "
             "stairs "
             "green (left darker), on ramps brown. Each storey is drawn below its ceiling (its walk surfaces + "
             "2.2 m).</p>\n"
             "<img src=\"images/top_view.png\" alt=\"top view\">\n";
    }
    if (!dhmImages.empty()) {
        h << "<h2>The digital human</h2>\n<div class=grid>";
        for (const auto& im : dhmImages) h << "<img src=\"" << im << "\" alt=\"DHM side view\">";
        h << "</div>\n";
    }
    if (!plotImages.empty()) {
        h << "<h2>Joint angles over the step phase: DHM against the reference clip</h2>\n"
             "<p class=note>By step mode where the walk has stair or ramp steps; on those the level clip is drawn "
             "dashed for comparison.</p>\n<div class=grid>";
        for (const auto& im : plotImages) h << "<img src=\"" << im << "\" alt=\"joint angle plot\">";
        h << "</div>\n";
    }
    if (!d.auditSection.empty()) h << d.auditSection;
    writeWalkTables(h, d);
    writeStairPeaks(h, d);
    writeGraphTables(h, d);
    if (!d.files.empty()) {
        h << "<h2>Files</h2>\n<ul>\n";
        for (const auto& f : d.files)
            h << "<li><a href=\"" << escapeMarkup(f) << "\">" << escapeMarkup(f) << "</a></li>\n";
        h << "</ul>\n";
    }
    for (const auto& n : d.notes) h << "<p class=note>" << escapeMarkup(n) << "</p>\n";
    h << "</body></html>\n";
    std::ofstream f(dir / "report.html");
    if (!f) return Error::runtime("report: cannot write " + (dir / "report.html").string());
    f << h.str();
    if (!f) return Error::runtime("report: write failed: " + (dir / "report.html").string());
    ctx.progress("report", 1.0);
    return images;
}

} // namespace host
