#include "gait/database.h"

#include "gait/export.h"
#include "io/bvh_reader.h"
#include "io/c3d_reader.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <fstream>

namespace host {
namespace fs = std::filesystem;

const SubjectEntry* GaitDatabase::find(const std::string& id) const {
    for (const auto& s : subjects)
        if (s.id == id) return &s;
    return nullptr;
}

namespace {

std::string lowerExt(const fs::path& p) {
    std::string e = p.extension().string();
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

Result<GaitDatabase> readManifest(const fs::path& folder, const fs::path& manifest) {
    std::ifstream in(manifest);
    if (!in) return Error::badInput(manifest.string() + ": cannot open the manifest");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const std::exception& e) {
        return Error::badInput(manifest.string() + ": not valid JSON (" + e.what() + ")");
    }
    GaitDatabase db;
    db.folder = folder;
    db.manifest = manifest;
    if (!j.is_object() || !j.contains("subjects") || !j["subjects"].is_array())
        return Error::badInput(manifest.string() + ": expected an object with a \"subjects\" array");
    db.name = j.value("name", manifest.stem().string());
    auto str = [](const nlohmann::json& e, const char* key) -> std::string {
        if (!e.contains(key) || e[key].is_null()) return {};
        return e[key].is_string() ? e[key].get<std::string>() : e[key].dump();
    };
    size_t k = 0;
    for (const auto& e : j["subjects"]) {
        const std::string where = manifest.string() + ": subjects[" + std::to_string(k++) + "]";
        if (!e.is_object()) return Error::badInput(where + ": not an object");
        SubjectEntry s;
        s.id = str(e, "id");
        const std::string file = str(e, "file");
        if (s.id.empty() || file.empty()) return Error::badInput(where + ": \"id\" and \"file\" are required");
        if (db.find(s.id)) return Error::badInput(where + ": subject id '" + s.id + "' appears twice");
        s.file = folder / file;
        if (!fs::exists(s.file)) return Error::badInput(where + ": clip '" + s.file.string() + "' does not exist");
        s.style = str(e, "style");
        s.ageGroup = str(e, "age_group");
        s.gender = str(e, "gender");
        s.source = str(e, "source");
        s.licence = str(e, "licence");
        if (e.contains("height_m") && !e["height_m"].is_null()) {
            if (!e["height_m"].is_number() || e["height_m"].get<double>() <= 0 || e["height_m"].get<double>() > 2.5)
                return Error::badInput(where + ": \"height_m\" must be a number in (0, 2.5] metres");
            s.height = e["height_m"].get<double>();
        }
        db.subjects.push_back(std::move(s));
    }
    if (db.subjects.empty()) return Error::badInput(manifest.string() + ": the manifest lists no subjects");
    return db;
}

} // namespace

Result<GaitDatabase> openGaitDatabase(const fs::path& folder, const std::optional<fs::path>& manifest) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) return Error::badInput(folder.string() + ": not a folder of clips");
    if (manifest) return readManifest(folder, *manifest);
    if (fs::exists(folder / "manifest.json")) return readManifest(folder, folder / "manifest.json");
    GaitDatabase db;
    db.folder = folder;
    db.name = folder.filename().string();
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
        if (!it->is_regular_file()) continue;
        const std::string e = lowerExt(it->path());
        if (e == ".bvh" || e == ".c3d") files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        SubjectEntry s;
        s.id = f.stem().string();
        // Two files with one stem in different subfolders keep apart by their folder.
        if (db.find(s.id)) s.id = fs::relative(f, folder).replace_extension().generic_string();
        s.file = f;
        db.subjects.push_back(std::move(s));
    }
    if (db.subjects.empty()) return Error::badInput(folder.string() + ": no .bvh or .c3d clips in the folder");
    return db;
}

Result<Clip> readClip(const fs::path& path) {
    const std::string e = lowerExt(path);
    if (e == ".bvh") return readBvh(path);
    if (e == ".c3d") {
        auto c = readC3d(path);
        if (!c) return c.error();
        return std::move(c->clip);
    }
    return Error::badInput(path.string() + ": unknown clip format (expected .bvh or .c3d)");
}

SubjectEntry builtinSubject() {
    SubjectEntry s;
    s.id = "builtin";
    s.style = "normal";
    s.ageGroup = "adult";
    s.height = 1.75;
    s.source = "walkscan built-in reference gait, synthesised from Perry & Burnfield (2010) normal-gait key values";
    s.licence = "same as walkscan";
    return s;
}

Result<SubjectGait> analyseSubject(Context& ctx, const SubjectEntry& subject, const GaitConfig& cfg) {
    SubjectGait out;
    out.subject = subject;
    if (subject.file.empty()) {
        auto g = analyseGait(ctx, cfg, defaultGaitMotion(), 0.0);
        if (!g) return g.error();
        out.gait = std::move(*g);
        return out;
    }
    auto clip = readClip(subject.file);
    if (!clip) return clip.error();
    // A clip written by walkscan itself is already a DHM motion.
    if (auto own = dhmMotionFromClip(*clip); own.ok()) {
        auto g = analyseGait(ctx, cfg, *own);
        if (!g) return g.error();
        out.gait = std::move(*g);
        return out;
    }
    auto rt = retargetClip(ctx, RetargetConfig{}, *clip);
    if (!rt) return rt.error();
    auto g = analyseGait(ctx, cfg, rt->motion, rt->landmarks.floorHeight);
    if (!g) return g.error();
    out.gait = std::move(*g);
    out.retarget = rt->report;
    return out;
}

} // namespace host
