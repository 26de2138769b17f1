// The audit's standards (shipped files, a user's overrides, refusals naming the key) and its files: audit.json,
// audit.csv and audit.bcfzip read back (minizip) with every XML file parsed by libxml2 and checked for the elements
// BCF 2.1 requires.
#include "audit/audit.h"
#include "model/model_build.h"
#include "navgraph/navgraph.h"
#include "report/views.h"
#include "scenes/scenes.h"

#include "test_data.h"

#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <unzip.h>

#include <fstream>
#include <map>
#include <set>

namespace {

std::filesystem::path writeJson(const std::string& name, const std::string& text) {
    const auto dir = testsupport::scratchDir("audit-standard");
    const auto path = dir / name;
    std::ofstream(path) << text;
    return path;
}

TEST(AuditStandard, ShippedStandardsCarryTheIssueValuesAndClauses) {
    auto ada = host::loadStandard("ada2010");
    ASSERT_TRUE(ada) << ada.error().message;
    ASSERT_NE(ada->find("door_clear_width_min"), nullptr);
    EXPECT_DOUBLE_EQ(ada->find("door_clear_width_min")->value, 0.815);
    EXPECT_EQ(ada->find("door_clear_width_min")->clause, "404.2.3");
    EXPECT_DOUBLE_EQ(ada->find("threshold_max")->value, 0.013);
    EXPECT_NEAR(ada->find("ramp_slope_max")->value, 1.0 / 12, 1e-4);
    auto din = host::loadStandard("din18040");
    ASSERT_TRUE(din) << din.error().message;
    EXPECT_DOUBLE_EQ(din->find("door_clear_width_min")->value, 0.90);
    EXPECT_DOUBLE_EQ(din->find("ramp_slope_max")->value, 0.06);
    auto jp = host::loadStandard("japan-bf");
    ASSERT_TRUE(jp) << jp.error().message;
    EXPECT_DOUBLE_EQ(jp->find("stair_riser_max")->value, 0.16);
    EXPECT_DOUBLE_EQ(jp->find("ramp_slope_low_rise_max")->value, 0.125);
    for (const auto& id : host::builtinStandards()) {
        auto s = host::loadStandard(id);
        ASSERT_TRUE(s) << id;
        for (const auto& [k, v] : s->values) EXPECT_FALSE(v.clause.empty()) << id << " " << k;
    }
}

TEST(AuditStandard, AUserFileOverridesAnyValueOfItsBase) {
    const auto path = writeJson("mine.json", R"({"base": "din18040", "values": {"door_clear_width_min": 0.95,
        "threshold_max": {"value": 0.01, "clause": "house rule 7"}}, "headroom_min": 2.1})");
    auto s = host::loadStandard(path.string());
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_DOUBLE_EQ(s->find("door_clear_width_min")->value, 0.95);
    EXPECT_EQ(s->find("door_clear_width_min")->clause, "4.3.3.2"); // the base's clause stays
    EXPECT_EQ(s->find("threshold_max")->clause, "house rule 7");
    EXPECT_DOUBLE_EQ(s->find("headroom_min")->value, 2.1);
    EXPECT_DOUBLE_EQ(s->find("ramp_slope_max")->value, 0.06); // untouched values are the base's
}

TEST(AuditStandard, UnknownKeysAndNonNumbersAreRefusedNamingTheKey) {
    auto unknown = host::loadStandard(writeJson("u.json", R"({"values": {"door_width_minimum": 0.9}})").string());
    ASSERT_FALSE(unknown);
    EXPECT_EQ(unknown.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(unknown.error().message.find("unknown key 'door_width_minimum'"), std::string::npos);
    EXPECT_NE(unknown.error().message.find("u.json"), std::string::npos);
    auto text = host::loadStandard(writeJson("t.json", R"({"threshold_max": "13 mm"})").string());
    ASSERT_FALSE(text);
    EXPECT_EQ(text.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(text.error().message.find("'threshold_max' must be a number"), std::string::npos);
    auto base = host::loadStandard(writeJson("b.json", R"({"base": "bs8300"})").string());
    ASSERT_FALSE(base);
    EXPECT_NE(base.error().message.find("bs8300"), std::string::npos);
    EXPECT_FALSE(host::loadStandard("nosuchstandard"));
}

/// The narrow scene audited once: its passage (0.70 m) and threshold (2 cm) fail ADA.
struct Audited {
    host::EnvironmentModel model;
    host::NavGraph graph;
    host::AuditResult audit;
};
const Audited& narrow() {
    static std::unique_ptr<Audited> a;
    if (a) return *a;
    a = std::make_unique<Audited>();
    host::Context ctx;
    auto scene = scenes::loadPreset(ctx, "narrow");
    auto scan = scenes::scanScene(ctx, {}, *scene);
    host::ModelConfig mcfg;
    mcfg.device = host::Device::Cpu;
    auto built = host::buildEnvironmentModel(ctx, mcfg, scan->cloud);
    EXPECT_TRUE(built);
    a->model = std::move(built->model);
    auto g = host::buildNavGraph(ctx, {}, a->model);
    EXPECT_TRUE(g);
    a->graph = std::move(*g);
    auto r = host::runAudit(ctx, {}, a->model, a->graph, *host::loadStandard("ada2010"), host::builtinProfiles(),
                            std::nullopt);
    EXPECT_TRUE(r);
    a->audit = std::move(*r);
    return *a;
}

/// The archive's entries by name.
std::map<std::string, std::string> readZip(const std::filesystem::path& path) {
    std::map<std::string, std::string> out;
    unzFile z = unzOpen(path.string().c_str());
    EXPECT_NE(z, nullptr) << path;
    if (!z) return out;
    for (int r = unzGoToFirstFile(z); r == UNZ_OK; r = unzGoToNextFile(z)) {
        char name[512];
        unz_file_info info;
        unzGetCurrentFileInfo(z, &info, name, sizeof name, nullptr, 0, nullptr, 0);
        EXPECT_EQ(unzOpenCurrentFile(z), UNZ_OK) << name;
        std::string data(info.uncompressed_size, '\0');
        const int n = unzReadCurrentFile(z, data.data(), unsigned(data.size()));
        EXPECT_EQ(n, int(data.size())) << name;
        EXPECT_EQ(unzCloseCurrentFile(z), UNZ_OK) << name << ": CRC mismatch"; // minizip checks the CRC here
        out[name] = data;
    }
    unzClose(z);
    return out;
}

xmlNode* child(xmlNode* n, const char* name) {
    for (xmlNode* c = n ? n->children : nullptr; c; c = c->next)
        if (c->type == XML_ELEMENT_NODE && std::string(reinterpret_cast<const char*>(c->name)) == name) return c;
    return nullptr;
}

/// A node's text (libxml2 allocates it; it is freed here).
std::string content(xmlNode* n) {
    xmlChar* v = n ? xmlNodeGetContent(n) : nullptr;
    std::string s = v ? reinterpret_cast<const char*>(v) : "";
    xmlFree(v);
    return s;
}

std::string attr(xmlNode* n, const char* name) {
    xmlChar* v = xmlGetProp(n, reinterpret_cast<const xmlChar*>(name));
    std::string s = v ? reinterpret_cast<const char*>(v) : "";
    xmlFree(v);
    return s;
}

TEST(AuditOutputs, BcfArchiveHoldsOneWellFormedTopicPerFailingFinding) {
    const auto& a = narrow();
    ASSERT_GT(a.audit.failCount(), 0u);
    const auto dir = testsupport::scratchDir("audit-bcf");
    auto files = host::writeAuditFiles(a.audit, a.model, &a.graph, dir);
    ASSERT_TRUE(files) << files.error().message;
    const auto zip = readZip(dir / "audit.bcfzip");
    ASSERT_TRUE(zip.count("bcf.version"));
    std::set<std::string> topics;
    for (const auto& [name, data] : zip) {
        if (name.size() > 4 && name.substr(name.size() - 4) == ".png") {
            EXPECT_EQ(data.substr(1, 3), "PNG") << name;
            continue;
        }
        xmlDoc* doc = xmlReadMemory(data.data(), int(data.size()), name.c_str(), nullptr, XML_PARSE_NONET);
        ASSERT_NE(doc, nullptr) << name << " is not well-formed XML";
        xmlNode* root = xmlDocGetRootElement(doc);
        const std::string rootName = reinterpret_cast<const char*>(root->name);
        if (name == "bcf.version") {
            EXPECT_EQ(rootName, "Version");
            EXPECT_EQ(attr(root, "VersionId"), "2.1");
        } else if (name.find("/markup.bcf") != std::string::npos) {
            const std::string folder = name.substr(0, name.find('/'));
            topics.insert(folder);
            EXPECT_EQ(rootName, "Markup");
            xmlNode* topic = child(root, "Topic");
            ASSERT_NE(topic, nullptr) << name;
            EXPECT_EQ(attr(topic, "Guid"), folder) << "the folder is named by the topic's GUID";
            for (const char* e : {"Title", "CreationDate", "CreationAuthor"})
                EXPECT_NE(child(topic, e), nullptr) << name << " lacks " << e;
            xmlNode* vp = child(root, "Viewpoints");
            ASSERT_NE(vp, nullptr) << name;
            EXPECT_FALSE(attr(vp, "Guid").empty());
            EXPECT_TRUE(zip.count(folder + "/" + content(child(vp, "Viewpoint"))));
            EXPECT_TRUE(zip.count(folder + "/" + content(child(vp, "Snapshot"))));
        } else if (name.find("/viewpoint.bcfv") != std::string::npos) {
            EXPECT_EQ(rootName, "VisualizationInfo");
            xmlNode* cam = child(root, "PerspectiveCamera");
            ASSERT_NE(cam, nullptr) << name;
            for (const char* e : {"CameraViewPoint", "CameraDirection", "CameraUpVector"}) {
                xmlNode* v = child(cam, e);
                ASSERT_NE(v, nullptr) << name << " lacks " << e;
                for (const char* c : {"X", "Y", "Z"}) EXPECT_NE(child(v, c), nullptr) << name << " " << e << "/" << c;
            }
            EXPECT_NE(child(cam, "FieldOfView"), nullptr);
        } else {
            ADD_FAILURE() << "unexpected entry " << name;
        }
        xmlFreeDoc(doc);
    }
    EXPECT_EQ(topics.size(), a.audit.failCount());
    for (const auto& t : topics) {
        EXPECT_TRUE(zip.count(t + "/viewpoint.bcfv")) << t;
        EXPECT_TRUE(zip.count(t + "/snapshot.png")) << t;
    }
}

TEST(AuditOutputs, JsonAndCsvListEveryFindingWithItsClause) {
    const auto& a = narrow();
    const nlohmann::json j = host::auditJson(a.audit);
    ASSERT_EQ(j["findings"].size(), a.audit.findings.size());
    size_t unmeasurable = 0;
    for (const auto& f : j["findings"]) {
        for (const char* k : {"kind", "location", "measured", "uncertainty", "limit", "clause", "pass", "routes"})
            EXPECT_TRUE(f.contains(k)) << k;
        EXPECT_EQ(f["location"].size(), 3u);
        // What the voxel cannot judge (the cable's and the threshold's bevels at 67 mm voxels) has no value and no
        // verdict, and says why.
        if (!f["measurable"].get<bool>()) {
            ++unmeasurable;
            EXPECT_TRUE(f["measured"].is_null() && f["uncertainty"].is_null() && f["pass"].is_null());
            EXPECT_NE(f["note"].get<std::string>().find("not measurable"), std::string::npos);
            continue;
        }
        EXPECT_GT(f["uncertainty"].get<double>(), 0);
    }
    EXPECT_GE(unmeasurable, size_t(1));
    EXPECT_NE(host::auditCsv(a.audit).find(",not measurable,"), std::string::npos);
    ASSERT_EQ(j["reachability"].size(), 3u);
    // The wheelchair does not pass the 0.70 m passage: some surface is unreachable, with a reason.
    bool blocked = false;
    for (const auto& s : j["reachability"][2]["surfaces"])
        if (!s["reachable"].get<bool>()) blocked = !s["reason"].get<std::string>().empty();
    EXPECT_TRUE(blocked) << j["reachability"][2].dump();
    const std::string csv = host::auditCsv(a.audit);
    EXPECT_EQ(size_t(std::count(csv.begin(), csv.end(), '\n')), a.audit.findings.size() + 1);
    EXPECT_NE(csv.find("404.2.3"), std::string::npos);
    // Corridors (with their narrow stretch as extent_m) and turning spaces are findings like the others, in the JSON
    // and in the CSV's last column; the standard carries its notes.
    size_t corridors = 0, turning = 0;
    for (const auto& f : j["findings"]) {
        const std::string kind = f["kind"].get<std::string>(), element = f["element"].get<std::string>();
        if (kind == "corridor_width" && element.rfind("corridor ", 0) == 0) {
            ++corridors;
            EXPECT_GE(f["extent_m"].get<double>(), 0.0);
            EXPECT_EQ(f["clause"].get<std::string>().rfind("403.5.1", 0), 0u) << element;
        }
        if (kind == "turning_space") {
            ++turning;
            EXPECT_EQ(f["clause"].get<std::string>(), "304.3.1");
        }
    }
    EXPECT_GE(corridors, 1u);
    EXPECT_GE(turning, 4u); // both sides of both openings at least
    EXPECT_EQ(csv.substr(0, csv.find('\n')).substr(csv.find('\n') - 9), ",extent_m");
    EXPECT_NE(csv.find("turning_space"), std::string::npos);
    EXPECT_TRUE(j["standard"].contains("notes"));
}

TEST(AuditOutputs, ACroppedPlanIsTheSameDrawnFromTheRunsOfPointsInItsWindow) {
    // The snapshots pass over the runs of points whose plan bounds miss their crop (planChunkBounds): each picture
    // must be the one drawn from every point, pixel for pixel, at each failing finding and at the model's corners.
    const Audited& a = narrow();
    const std::vector<glm::vec4> chunks = host::planChunkBounds(a.model);
    ASSERT_EQ(chunks.size(), (a.model.size() + host::PLAN_CHUNK_POINTS - 1) / host::PLAN_CHUNK_POINTS);
    std::vector<glm::dvec3> places;
    for (const auto& f : a.audit.findings)
        if (f.fails()) places.push_back(f.location);
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const auto& p : a.model.points) lo = glm::min(lo, p), hi = glm::max(hi, p);
    places.push_back(glm::dvec3(lo) + a.model.origin);
    places.push_back(glm::dvec3(hi) + a.model.origin);
    ASSERT_GE(places.size(), 4u);
    for (const auto& at : places) {
        const host::Image all = host::renderAuditPlan(a.audit, a.model, &a.graph, 480, at, 3.0);
        const host::Image runs =
            host::renderAuditPlan(a.audit, a.model, &a.graph, 480, at, 3.0, nullptr, {1, 0}, &chunks);
        ASSERT_EQ(all.width, runs.width);
        ASSERT_EQ(all.height, runs.height);
        size_t differ = 0;
        for (size_t k = 0; k < all.pixels.size(); ++k)
            differ += all.pixels[k].r != runs.pixels[k].r || all.pixels[k].g != runs.pixels[k].g ||
                      all.pixels[k].b != runs.pixels[k].b || all.pixels[k].a != runs.pixels[k].a;
        EXPECT_EQ(differ, 0u) << "at " << at.x << ", " << at.y;
    }
}

} // namespace
