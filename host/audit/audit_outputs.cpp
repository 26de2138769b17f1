// The audit's files: audit.json, audit.csv, the plan, the HTML section and audit.html.
#include "audit/audit.h"
#include "report/report_html.h"

#include "report/views.h"

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace host {

namespace {

std::string num(double v, int decimals = 4) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

std::string csvField(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

/// A value for people: millimetres, or a slope as a percentage and 1:N.
std::string display(double v, const std::string& unit) {
    if (unit == "ratio") return num(100 * v, 1) + " % (1:" + (v > 1e-6 ? num(1 / v, 1) : std::string("inf")) + ")";
    return num(1000 * v, 0) + " mm";
}

Status writeFile(const std::filesystem::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) return Error::runtime("cannot write '" + path.string() + "'");
    return Ok{};
}

} // namespace

nlohmann::json auditJson(const AuditResult& a) {
    nlohmann::json j;
    j["standard"] = {{"id", a.standard.id}, {"name", a.standard.name}, {"notes", a.standard.notes}};
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [k, v] : a.standard.values) values[k] = {{"value", v.value}, {"clause", v.clause}};
    j["standard"]["values"] = values;
    j["voxel_size_m"] = a.voxelSize;
    j["scan_noise_m"] = a.config.scanNoise;
    j["from"] = {a.from.x, a.from.y, a.from.z};
    j["findings_count"] = a.findings.size();
    j["fail_count"] = a.failCount();
    nlohmann::json list = nlohmann::json::array();
    for (size_t i = 0; i < a.findings.size(); ++i) {
        const Finding& f = a.findings[i];
        list.push_back({{"id", i + 1},
                        {"kind", findingKindName(f.kind)},
                        {"element", f.element},
                        {"location", {f.location.x, f.location.y, f.location.z}},
                        {"measured", f.measurable ? nlohmann::json(f.measured) : nlohmann::json(nullptr)},
                        {"uncertainty", f.measurable ? nlohmann::json(f.uncertainty) : nlohmann::json(nullptr)},
                        {"unit", f.unit},
                        {"limit", f.limit},
                        {"limit_key", f.limitKey},
                        {"limit_is_minimum", f.isMinimum},
                        {"clause", f.clause},
                        {"pass", f.measurable ? nlohmann::json(f.pass) : nlohmann::json(nullptr)},
                        {"measurable", f.measurable},
                        {"note", f.note},
                        {"extent_m", f.extent},
                        {"routes", f.routes}});
    }
    j["findings"] = list;
    nlohmann::json reach = nlohmann::json::array();
    for (const auto& p : a.reachability) {
        nlohmann::json surfaces = nlohmann::json::array();
        for (const auto& s : p.surfaces) {
            nlohmann::json e = {{"surface", s.surfaceId},
                                {"centroid", {s.centroid.x, s.centroid.y, s.centroid.z}},
                                {"area_m2", s.area},
                                {"reachable", s.reachable}};
            if (!s.reachable) {
                e["reason"] = s.reason;
                e["blocked_by"] = s.blockedBy >= 0 ? nlohmann::json(s.blockedBy + 1) : nlohmann::json(nullptr);
            }
            surfaces.push_back(e);
        }
        reach.push_back({{"profile", p.profile}, {"surfaces", surfaces}});
    }
    j["reachability"] = reach;
    nlohmann::json t = nlohmann::json::object();
    for (const auto& s : a.timings) t[s.stage] = s.seconds;
    j["timings_s"] = t;
    return j;
}

std::string auditCsv(const AuditResult& a) {
    std::ostringstream os;
    os << "id,kind,element,x,y,z,measured,uncertainty,unit,limit,limit_key,clause,pass,routes,extent_m\n";
    for (size_t i = 0; i < a.findings.size(); ++i) {
        const Finding& f = a.findings[i];
        std::string routes;
        for (const auto& r : f.routes) routes += (routes.empty() ? "" : ";") + r;
        os << i + 1 << "," << findingKindName(f.kind) << "," << csvField(f.element) << "," << num(f.location.x, 3)
           << "," << num(f.location.y, 3) << "," << num(f.location.z, 3) << ","
           << (f.measurable ? num(f.measured, 5) : std::string()) << ","
           << (f.measurable ? num(f.uncertainty, 5) : std::string()) << "," << f.unit << "," << num(f.limit, 5) << ","
           << f.limitKey << "," << csvField(f.clause) << ","
           << (!f.measurable ? "not measurable"
               : f.pass      ? "pass"
                             : "fail")
           << "," << csvField(routes) << "," << num(f.extent, 3) << "\n";
    }
    return os.str();
}

Image renderAuditPlan(const AuditResult& a, const EnvironmentModel& model, const NavGraph* graph, int width,
                      std::optional<glm::dvec3> focus, double radius, const std::vector<uint8_t>* belowCeiling,
                      glm::vec2 heightRange, const std::vector<glm::vec4>* chunkBounds) {
    TopViewConfig cfg;
    cfg.belowCeiling = belowCeiling;
    cfg.heightRange = heightRange;
    cfg.chunkBounds = chunkBounds;
    cfg.width = width;
    cfg.maxHeight = focus ? width : 1400;
    cfg.drawCylinders = false;
    cfg.ceilingHeadroom = a.config.planHeadroom;
    if (focus) {
        const glm::dvec2 c = glm::dvec2(*focus - model.origin);
        cfg.windowLo = c - glm::dvec2(radius), cfg.windowHi = c + glm::dvec2(radius);
    }
    for (size_t i = 0; i < a.findings.size(); ++i) {
        const Finding& f = a.findings[i];
        // Passing findings are marked without a number, so the plan's numbers are the failures to look at.
        // What the voxel cannot judge is grey.
        const Rgba colour = !f.measurable ? Rgba{128, 128, 128, 255}
                            : f.pass      ? Rgba{44, 160, 44, 255}
                                          : Rgba{214, 39, 40, 255};
        cfg.markers.push_back({glm::dvec2(f.location - model.origin), colour,
                               !f.fails() && !focus ? std::string() : std::to_string(i + 1)});
    }
    return renderTopView(cfg, model, graph, nullptr, nullptr);
}

std::string auditHtmlSection(const AuditResult& a, const std::string& planImage) {
    std::ostringstream h;
    h << "<h2>Accessibility audit: " << escapeMarkup(a.standard.name) << "</h2>\n<p>" << a.findings.size()
      << " findings, <b>" << a.failCount() << " fail</b>; measured from the model (voxel " << num(1000 * a.voxelSize, 0)
      << " mm, scan noise " << num(1000 * a.config.scanNoise, 1) << " mm). Reachability from (" << num(a.from.x, 2)
      << ", " << num(a.from.y, 2) << ", " << num(a.from.z, 2) << ").</p>\n";
    if (!planImage.empty())
        h << "<p><img src=\"" << escapeMarkup(planImage)
          << "\" alt=\"audit plan: failing findings numbered in red, passing ones green\" "
             "style=\"max-width:100%\"></p>\n";
    h << "<table>\n<tr><th>#</th><th>kind</th><th>element</th><th>location (m)</th><th>measured</th><th>&plusmn;</th>"
         "<th>limit</th><th>clause</th><th>result</th><th>routes</th><th>extent (m)</th></tr>\n";
    for (size_t i = 0; i < a.findings.size(); ++i) {
        const Finding& f = a.findings[i];
        std::string routes;
        for (const auto& r : f.routes) routes += (routes.empty() ? "" : ", ") + r;
        h << "<tr" << (f.fails() ? " style=\"background:#fde0e0\"" : "") << "><td>" << i + 1 << "</td><td>"
          << findingKindName(f.kind) << "</td><td>" << escapeMarkup(f.element) << "</td><td>" << num(f.location.x, 2)
          << ", " << num(f.location.y, 2) << ", " << num(f.location.z, 2) << "</td><td>"
          << (f.measurable ? display(f.measured, f.unit) : std::string("&mdash;")) << "</td><td>"
          << (f.measurable ? display(f.uncertainty, f.unit == "ratio" ? "ratio" : "m") : std::string("&mdash;"))
          << "</td><td>" << (f.isMinimum ? "&ge; " : "&le; ") << display(f.limit, f.unit) << "</td><td>"
          << escapeMarkup(f.clause) << "</td><td>"
          << (!f.measurable ? escapeMarkup(f.note)
              : f.pass      ? std::string("pass")
                            : std::string("<b>fail</b>"))
          << "</td><td>" << escapeMarkup(routes) << "</td><td>" << (f.extent > 0 ? num(f.extent, 2) : std::string())
          << "</td></tr>\n";
    }
    h << "</table>\n<h3>Reachability</h3>\n<table>\n<tr><th>profile</th><th>walk surface</th><th>area (m&sup2;)</th>"
         "<th>reachable</th><th>blocked by</th></tr>\n";
    for (const auto& p : a.reachability)
        for (const auto& s : p.surfaces) {
            h << "<tr><td>" << escapeMarkup(p.profile) << "</td><td>" << s.surfaceId << "</td><td>" << num(s.area, 1)
              << "</td><td>" << (s.reachable ? "yes" : "<b>no</b>") << "</td><td>";
            if (!s.reachable && s.blockedBy >= 0) h << "#" << s.blockedBy + 1 << " ";
            if (!s.reachable) h << escapeMarkup(s.reason);
            h << "</td></tr>\n";
        }
    h << "</table>\n";
    return h.str();
}

Result<std::vector<std::string>> writeAuditFiles(const AuditResult& a, const EnvironmentModel& model,
                                                 const NavGraph* graph, const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir / "images", ec);
    if (ec) return Error::runtime("cannot create '" + (dir / "images").string() + "': " + ec.message());
    std::vector<std::string> files;
    WS_TRY(writeFile(dir / "audit.json", auditJson(a).dump(2) + "\n"));
    files.push_back("audit.json");
    WS_TRY(writeFile(dir / "audit.csv", auditCsv(a)));
    files.push_back("audit.csv");
    // The plan and the BCF snapshots cut the model at the same ceilings: the mask is computed once for both. The
    // plan (a serial pass over the points and a PNG encoding) is drawn beside the snapshots, which run in parallel
    // among themselves, and written once both are done.
    const std::vector<uint8_t> below = belowCeilingMask(model, a.config.planHeadroom);
    Result<std::vector<uint8_t>> plan = Error::runtime("not rendered");
    tbb::task_group planTask;
    planTask.run([&] {
        tbb::this_task_arena::isolate(
            [&] { plan = encodePng(renderAuditPlan(a, model, graph, 1400, std::nullopt, 3.0, &below)); });
    });
    Status bcf = Ok{};
    tbb::this_task_arena::isolate([&] { bcf = writeBcfZip(a, model, graph, dir / "audit.bcfzip", &below); });
    planTask.wait();
    if (!plan) return plan.error().withContext((dir / "images" / "audit_plan.png").string());
    WS_TRY(writeFile(dir / "images" / "audit_plan.png", std::string(plan->begin(), plan->end())));
    files.push_back("images/audit_plan.png");
    const std::string page = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>walkscan audit</title>"
                             "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
                             "td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}</style></head><body>\n" +
                             auditHtmlSection(a, "images/audit_plan.png") + "</body></html>\n";
    WS_TRY(writeFile(dir / "audit.html", page));
    files.push_back("audit.html");
    WS_TRY(bcf);
    files.push_back("audit.bcfzip");
    return files;
}

} // namespace host
