// audit.bcfzip: the failing findings as BCF 2.1 topics (buildingSMART BIM Collaboration Format), written with
// minizip. Each topic folder holds markup.bcf, viewpoint.bcfv and snapshot.png; bcf.version says 2.1.
#include "audit/audit.h"
#include "report/report_html.h"

#include "report/views.h"

#include <tbb/parallel_for.h>
#include <zip.h>

#include <glm/glm.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace host {

namespace {

uint64_t mix(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// A version-4-shaped GUID derived from the text, so the same finding of the same model keeps its topic id.
std::string guidOf(const std::string& text) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    const uint64_t a = mix(h), b = mix(h ^ 0x5bd1e995ull);
    char buf[40];
    std::snprintf(buf, sizeof buf, "%08x-%04x-4%03x-%04x-%012llx", unsigned(a >> 32), unsigned((a >> 16) & 0xffff),
                  unsigned(a & 0xfff), unsigned(0x8000 | ((b >> 48) & 0x3fff)),
                  static_cast<unsigned long long>(b & 0xffffffffffffull));
    return buf;
}

std::string num(double v) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.6f", v);
    return buf;
}

std::string xyz(const char* tag, glm::dvec3 v) {
    return std::string("<") + tag + "><X>" + num(v.x) + "</X><Y>" + num(v.y) + "</Y><Z>" + num(v.z) + "</Z></" + tag +
           ">";
}

std::tm nowUtc() {
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    return tm;
}

std::string isoDate(const std::tm& tm) {
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

Status addFile(zipFile zf, const std::string& name, const void* data, size_t size, const std::string& archive,
               const std::tm& when) {
    zip_fileinfo info{};
    info.tmz_date = {uInt(when.tm_sec),  uInt(when.tm_min), uInt(when.tm_hour),
                     uInt(when.tm_mday), uInt(when.tm_mon), uInt(when.tm_year + 1900)};
    if (zipOpenNewFileInZip(zf, name.c_str(), &info, nullptr, 0, nullptr, 0, nullptr, Z_DEFLATED,
                            Z_DEFAULT_COMPRESSION) != ZIP_OK)
        return Error::runtime(archive + ": cannot add " + name);
    const int w = zipWriteInFileInZip(zf, data, unsigned(size));
    if (zipCloseFileInZip(zf) != ZIP_OK || w != ZIP_OK) return Error::runtime(archive + ": cannot write " + name);
    return Ok{};
}

std::string markup(const Finding& f, size_t number, const std::string& topic, const std::string& viewpoint,
                   const std::string& date, const std::string& standard) {
    const std::string measured = f.unit == "ratio" ? num(f.measured) + " (rise/run)" : num(f.measured) + " m";
    const std::string limit = f.unit == "ratio" ? num(f.limit) + " (rise/run)" : num(f.limit) + " m";
    std::string title = "#";
    title += std::to_string(number);
    title += std::string(" ") + findingKindName(f.kind) + ": " + f.element;
    const std::string desc = f.element + ": measured " + measured + " +/- " + num(f.uncertainty) + ", " +
                             (f.isMinimum ? "minimum " : "maximum ") + limit + " (" + standard + " " + f.clause +
                             ") at " + num(f.location.x) + ", " + num(f.location.y) + ", " + num(f.location.z);
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
           "<Markup xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n"
           "  <Topic Guid=\"" +
           topic + "\" TopicType=\"Issue\" TopicStatus=\"Open\">\n    <Title>" + escapeMarkup(title) +
           "</Title>\n    <Priority>Normal</Priority>\n    <Labels>" + findingKindName(f.kind) +
           "</Labels>\n    <CreationDate>" + date +
           "</CreationDate>\n    <CreationAuthor>walkscan</CreationAuthor>\n    <Description>" + escapeMarkup(desc) +
           "</Description>\n  </Topic>\n  <Viewpoints Guid=\"" + viewpoint +
           "\">\n    <Viewpoint>viewpoint.bcfv</Viewpoint>\n    <Snapshot>snapshot.png</Snapshot>\n  </Viewpoints>\n"
           "</Markup>\n";
}

/// A perspective camera 2.5 m away in plan and 1.7 m above the finding, looking at a point 0.3 m above it.
std::string viewpoint(const Finding& f, const std::string& guid) {
    const glm::dvec3 target = f.location + glm::dvec3(0, 0, 0.3);
    const glm::dvec3 eye = f.location + glm::dvec3(-1.77, -1.77, 1.7);
    const glm::dvec3 dir = glm::normalize(target - eye);
    const glm::dvec3 up = glm::normalize(glm::cross(glm::cross(dir, glm::dvec3(0, 0, 1)), dir));
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
           "<VisualizationInfo Guid=\"" +
           guid + "\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <PerspectiveCamera>\n    " +
           xyz("CameraViewPoint", eye) + "\n    " + xyz("CameraDirection", dir) + "\n    " + xyz("CameraUpVector", up) +
           "\n    <FieldOfView>60</FieldOfView>\n  </PerspectiveCamera>\n"
           "</VisualizationInfo>\n";
}

} // namespace

Status writeBcfZip(const AuditResult& a, const EnvironmentModel& model, const NavGraph* graph,
                   const std::filesystem::path& path, const std::vector<uint8_t>* belowCeiling) {
    const std::string archive = path.string();
    zipFile zf = zipOpen(archive.c_str(), APPEND_STATUS_CREATE);
    if (!zf) return Error::runtime(archive + ": cannot create");
    auto run = [&]() -> Status {
        const std::string version =
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<Version VersionId=\"2.1\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">"
            "\n  <DetailedVersion>2.1</DetailedVersion>\n</Version>\n";
        const std::tm now = nowUtc();
        const std::string date = isoDate(now);
        WS_TRY(addFile(zf, "bcf.version", version.data(), version.size(), archive, now));
        std::vector<uint8_t> own; // the mask, once for all snapshots
        if (!belowCeiling || belowCeiling->size() != model.points.size())
            own = belowCeilingMask(model, a.config.planHeadroom);
        const std::vector<uint8_t>& below = own.empty() ? *belowCeiling : own;
        const glm::vec2 heights = pointHeightRange(model);            // and the heights that shade them
        const std::vector<glm::vec4> chunks = planChunkBounds(model); // and where each run of points lies
        // A topic per failing finding (not those the voxel cannot judge). The snapshots (each a pass over the
        // model's points and a PNG encoding) are independent: they are rendered in parallel, then added in order.
        std::vector<size_t> failing;
        for (size_t i = 0; i < a.findings.size(); ++i)
            if (a.findings[i].fails()) failing.push_back(i);
        std::vector<Result<std::vector<uint8_t>>> snapshots(failing.size(), Error::runtime("not rendered"));
        tbb::parallel_for(size_t(0), failing.size(), [&](size_t k) {
            snapshots[k] = encodePng(
                renderAuditPlan(a, model, graph, 480, a.findings[failing[k]].location, 3.0, &below, heights, &chunks));
        });
        for (size_t k = 0; k < failing.size(); ++k) {
            const size_t i = failing[k];
            const Finding& f = a.findings[i];
            const std::string key = a.standard.id + "|" + findingKindName(f.kind) + "|" + f.element + "|" +
                                    num(f.location.x) + "," + num(f.location.y) + "," + num(f.location.z);
            const std::string topic = guidOf(key), vp = guidOf(key + "|viewpoint");
            const std::string m = markup(f, i + 1, topic, vp, date, a.standard.name);
            WS_TRY(addFile(zf, topic + "/markup.bcf", m.data(), m.size(), archive, now));
            const std::string v = viewpoint(f, vp);
            WS_TRY(addFile(zf, topic + "/viewpoint.bcfv", v.data(), v.size(), archive, now));
            const auto& png = snapshots[k];
            if (!png) return png.error().withContext(archive);
            WS_TRY(addFile(zf, topic + "/snapshot.png", png->data(), png->size(), archive, now));
        }
        return Ok{};
    };
    Status s = run();
    if (zipClose(zf, nullptr) != ZIP_OK && s) return Error::runtime(archive + ": cannot finish the archive");
    return s;
}

} // namespace host
