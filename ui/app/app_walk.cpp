// The App's walk: starting it, taking its result, the DHM's playback and capsules, footprints, the walk panel
// (play, pause, speed, scrubber, joint-angle plots against the reference, metrics, export).
#include "ui/app/app.h"

#include "pipeline/pipeline.h"

#include "ui/render/renderer.h"
#include "ui/view/dhm_shapes.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace ui {

namespace {
constexpr double RAD_TO_DEG = 57.29577951308232;
const uint32_t DHM_TRUNK = packRgba(235, 190, 150), DHM_LEFT = packRgba(60, 120, 250),
               DHM_RIGHT = packRgba(250, 120, 40);
} // namespace

void App::startWalk() {
    if (m_walkJob.isRunning()) return;
    auto request = requestFor("Walk");
    if (!request) return;
    const WalkRequest req = *request;
    const BuiltModel model{m_scene.model(), m_scene.graph()};
    const std::filesystem::path folder = m_subjectFolder;
    status("walking '" + req.subject + "' in the background");
    m_walkJob.start("walk", [model, req, folder](host::Context& ctx) { return computeWalk(ctx, model, req, folder); });
}

void App::takeWalkResult() {
    if (!m_walkJob.hasResult()) return;
    auto r = m_walkJob.take();
    if (!r) {
        fail("Walk: " + r.error().message, r.error().code == host::ErrorCode::BadInput ? 2 : 1);
        return;
    }
    m_walkResult = *r;
    const auto& w = m_walkResult->walk;
    m_scene.setRoute(m_walkResult->route);
    m_routeDirty = true;
    m_playback.reset(w.motion.duration(), w.motion.frameTime);
    m_shownFrame = SIZE_MAX;
    if (auto s = uploadFootprints(); !s) fail(s.error().message, 1);
    char buf[200];
    std::snprintf(buf, sizeof buf, "walk: %d steps, %zu frames, %.2f m in %.2f s%s", w.metrics.steps, w.metrics.frames,
                  w.metrics.pathLength, w.metrics.duration, w.reachedGoal ? ", goal reached" : ", goal NOT reached");
    status(buf);
    m_summary["walks"].push_back({{"steps", w.metrics.steps},
                                  {"frames", w.metrics.frames},
                                  {"duration_s", w.metrics.duration},
                                  {"path_length_m", w.metrics.pathLength},
                                  {"reached_goal", w.reachedGoal}});
}

host::Status App::uploadFootprints() {
    ShapeSet s;
    if (m_walkResult && m_scene.model()) {
        const glm::dvec3 shift = m_scene.model()->origin - m_scene.renderOrigin();
        for (const auto& f : m_walkResult->walk.footprints) {
            const glm::vec3 heel = glm::vec3(f.heel + shift) + glm::vec3(0, 0, 0.01f);
            const glm::vec3 toe = heel + 0.2f * glm::vec3(std::cos(f.yaw), std::sin(f.yaw), 0.f);
            s.cylinders.push_back({heel, 0.04f, toe, f.side == host::Side::Left ? DHM_LEFT : DHM_RIGHT});
        }
    }
    return m_renderer->layers().setShapes(Layer::Footprints, s);
}

void App::updateWalk() {
    takeWalkResult();
    if (!m_walkResult) return;
    m_playback.advance(m_lastDt);
    const auto& motion = m_walkResult->walk.motion;
    if (motion.frames.empty()) return;
    const size_t frame = std::min(m_playback.frameIndex(), motion.frames.size() - 1);
    if (frame == m_shownFrame) return;
    m_shownFrame = frame;
    const host::DhmPose pose = host::dhmForwardKinematics(motion.body, motion.frames[frame]);
    ShapeSet s;
    const glm::dvec3 shift = m_scene.model() ? m_scene.model()->origin - m_scene.renderOrigin() : glm::dvec3(0.0);
    appendDhmCapsules(pose, motion.body.height, shift, s, DHM_TRUNK, DHM_LEFT, DHM_RIGHT);
    if (auto st = m_renderer->layers().setShapes(Layer::Dhm, s); !st) fail(st.error().message, 1);
    m_dhmPelvis = m_scene.toWorld(glm::vec3(pose.position[0] + shift));
    if (m_followDhm) m_camera.setTarget(glm::vec3(pose.position[0] + shift));
}

void App::exportWalk(const std::filesystem::path& dir) {
    if (!m_walkResult || !m_scene.model()) return;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        fail("export: cannot create " + dir.string() + ": " + ec.message(), 1);
        return;
    }
    // The files `walkscan walk` writes, in world coordinates (host::writeWalkFiles), and the report `walkscan run`
    // writes, from what the viewer holds.
    const BuiltModel model{m_scene.model(), m_scene.graph()};
    auto files = host::writeWalkFiles(dir, *m_walkResult);
    if (!files) return fail("export: " + files.error().message, 1);
    host::ReportData report = host::reportInputs(model, m_walkResult.get());
    report.title = "walkscan-ui: walk report";
    report.scene = "viewer session";
    report.device = model.model->device;
    report.files = *files;
    host::Context ctx;
    if (auto r = host::writeReportStage(ctx, report, dir); !r) return fail("export: " + r.error().message, 1);
    std::string list;
    for (const auto& f : *files) list += f + ", ";
    status("exported " + list + "report.html to " + dir.string());
}

void App::panelWalk() {
    if (!ImGui::CollapsingHeader("Walk", ImGuiTreeNodeFlags_DefaultOpen)) return;
    if (m_walkJob.isRunning()) {
        JobProgress p = m_walkJob.progress();
        ImGui::ProgressBar(static_cast<float>(p.fraction), ImVec2(-1, 0),
                           p.stage.empty() ? "walking" : p.stage.c_str());
        if (ImGui::Button("Cancel walk")) m_walkJob.cancel();
    }
    if (!m_walkResult) {
        ImGui::TextDisabled("press Walk (Route and subject) to compute the DHM's walk");
        return;
    }
    const auto& w = m_walkResult->walk;
    if (ImGui::Button(m_playback.isPlaying() ? "Pause" : "Play")) {
        if (m_playback.isPlaying())
            m_playback.pause();
        else {
            if (m_playback.atEnd()) m_playback.seek(0);
            m_playback.play();
        }
    }
    ImGui::SameLine();
    float speed = static_cast<float>(m_playback.speed());
    ImGui::SetNextItemWidth(100);
    if (ImGui::SliderFloat("speed", &speed, 0.1f, 4.f, "%.2fx")) m_playback.setSpeed(speed);
    ImGui::SameLine();
    ImGui::Checkbox("follow", &m_followDhm);
    float t = static_cast<float>(m_playback.time());
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##time", &t, 0.f, static_cast<float>(m_playback.duration()), "%.2f s")) m_playback.seek(t);

    // Joint angles of the walk (left side, degrees over time) against the subject's reference over one cycle.
    const struct {
        const char* label;
        host::DhmDof dof;
    } plots[] = {{"hip flexion L", host::DhmDof::HipLFlexion},
                 {"knee flexion L", host::DhmDof::KneeLFlexion},
                 {"ankle dorsiflexion L", host::DhmDof::AnkleLDorsiflexion}};
    for (const auto& p : plots) {
        std::vector<float> walkDeg, refDeg;
        walkDeg.reserve(w.motion.frames.size());
        for (const auto& fr : w.motion.frames) walkDeg.push_back(static_cast<float>(fr[size_t(p.dof)] * RAD_TO_DEG));
        for (double v : m_walkResult->subject->gait.cycleCurves[size_t(p.dof)].mean)
            refDeg.push_back(static_cast<float>(v * RAD_TO_DEG));
        char overlay[64];
        const size_t fi = std::min(m_shownFrame, walkDeg.empty() ? size_t(0) : walkDeg.size() - 1);
        std::snprintf(overlay, sizeof overlay, "%s: %.1f°", p.label,
                      walkDeg.empty() ? 0.0 : static_cast<double>(walkDeg[fi]));
        // PlotLines takes its width from the next item width when the size's x is 0 (a negative x is not "fill" there:
        // it draws nothing).
        ImGui::PushID(p.label);
        ImGui::SetNextItemWidth(-1);
        ImGui::PlotLines("##walk", walkDeg.data(), static_cast<int>(walkDeg.size()), 0, overlay, FLT_MAX, FLT_MAX,
                         ImVec2(0, 50));
        ImGui::SetNextItemWidth(-1);
        ImGui::PlotLines("##ref", refDeg.data(), static_cast<int>(refDeg.size()), 0, "reference cycle", FLT_MAX,
                         FLT_MAX, ImVec2(0, 35));
        ImGui::PopID();
    }
    if (ImGui::BeginTable("metrics", 2, ImGuiTableFlags_BordersInnerH)) {
        auto row = [](const char* k, double v, int decimals, const char* unit) {
            char text[64];
            std::snprintf(text, sizeof text, "%.*f%s", decimals, v, unit);
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(k);
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(text);
        };
        row("steps", w.metrics.steps, 0, "");
        row("path length", w.metrics.pathLength, 2, " m");
        row("duration", w.metrics.duration, 2, " s");
        row("cadence", w.metrics.cadence, 1, " steps/min");
        row("speed", w.metrics.speed, 2, " m/s");
        row("foot slip", w.metrics.footSlipMm, 1, " mm");
        row("penetration", w.metrics.penetrationMm, 1, " mm");
        row("fallbacks", w.metrics.fallbacks, 0, "");
        ImGui::EndTable();
    }
    ImGui::SetNextItemWidth(190);
    ImGui::InputText("##export", &m_exportDir);
    ImGui::SameLine();
    if (ImGui::Button("Export BVH, CSV, metrics")) exportWalk(m_exportDir);
}

} // namespace ui
