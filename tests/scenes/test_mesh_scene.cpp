// OBJ mesh scenes: the reader's errors, and the dungeon mesh scanned with its stairs labelled.
#include "scenes/obj_reader.h"
#include "scenes/scenes.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

namespace {

std::filesystem::path writeFile(const std::string& name, const std::string& text) {
    static const auto dir = testsupport::scratchDir("mesh-files");
    const auto p = dir / name;
    std::ofstream(p) << text;
    return p;
}

std::string readError(const std::string& name, const std::string& text) {
    const auto p = writeFile(name, text);
    auto r = scenes::readObj(p, false);
    EXPECT_FALSE(r.ok());
    if (r.ok()) return "";
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find(p.string()), std::string::npos) << r.error().message;
    return r.error().message;
}

/// A closed 10 m × 6 m × 3 m room (faces wound to face inward) with five steps.
std::string roomObj() {
    std::string s;
    int base = 0;
    auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1, bool inward) {
        const double v[8][3] = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
                                {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}};
        for (auto& p : v)
            s += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
        const int f[6][4] = {{1, 4, 3, 2}, {5, 6, 7, 8}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 4, 8, 7}, {4, 1, 5, 8}};
        for (auto& q : f) {
            s += "f";
            for (int k = 0; k < 4; ++k) s += " " + std::to_string(base + q[inward ? 3 - k : k]);
            s += "\n";
        }
        base += 8;
    };
    box(0, 0, 0, 10, 6, 3, true);
    // Steps as game meshes model them: each a slab from the tread below to its own.
    for (int i = 0; i < 5; ++i) box(6 + 0.28 * i, 1, 0.17 * i, 6 + 0.28 * (i + 1), 2.2, 0.17 * (i + 1), false);
    return s;
}

} // namespace

TEST(ObjReader, ReadsPolygonsAndNegativeIndices) {
    const auto p =
        writeFile("quad.obj", "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf -4//1 -3//1 -2//1 -1//1\n");
    auto r = scenes::readObj(p, false);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->triangles.size(), 2u);
    auto y = scenes::readObj(p, true);
    ASSERT_TRUE(y.ok());
    EXPECT_DOUBLE_EQ(y->vertices[2].z, 1.0) << "Y-up: y becomes z";
    EXPECT_DOUBLE_EQ(y->vertices[2].y, 0.0);
}

TEST(ObjReader, BadFilesNameTheFileLineAndProblem) {
    EXPECT_NE(readError("empty.obj", "# nothing\nv 0 0 0\n").find("no triangles"), std::string::npos);
    EXPECT_NE(readError("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n").find("line 2"), std::string::npos);
    EXPECT_NE(
        readError("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").find("line 4: face index 9 is out of range"),
        std::string::npos);
    EXPECT_NE(readError("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n").find("fewer than three"), std::string::npos);
    EXPECT_NE(readError("text.obj", "v 0 zero 0\n").find("line 1"), std::string::npos);
    host::Context ctx;
    auto missing = scenes::loadMeshScene(ctx, {}, "/nonexistent/mesh.obj");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().message.find("/nonexistent/mesh.obj"), std::string::npos);
}

TEST(MeshScene, SmallRoomGetsStationsStairsAndLabels) {
    host::Context ctx;
    const auto p = writeFile("room.obj", roomObj());
    auto s = scenes::loadMeshScene(ctx, {}, p);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_GE(s->stations.size(), 1u);
    ASSERT_EQ(s->truth.stairs.size(), 1u);
    EXPECT_NEAR(s->truth.stairs[0].riser, 0.17, 1e-6);
    scenes::ScanConfig cfg;
    cfg.targetPoints = 40000;
    auto scan = scenes::scanScene(ctx, cfg, *s);
    ASSERT_TRUE(scan.ok());
    std::map<scenes::SurfaceClass, size_t> n;
    for (size_t i = 0; i < scan->cloud.size(); ++i) {
        const auto cls = scenes::SurfaceClass(scan->cloud.label[i]);
        n[cls]++;
        // The room's floor is wound downward (inward box); seen from above it is still the floor.
        if (cls == scenes::SurfaceClass::Floor) {
            EXPECT_NEAR(scan->cloud.positions[i].z, 0.0, 0.02);
        } else if (cls == scenes::SurfaceClass::Ceiling) {
            EXPECT_NEAR(scan->cloud.positions[i].z, 3.0, 0.02);
        }
    }
    EXPECT_GT(n[scenes::SurfaceClass::Floor], 1000u);
    EXPECT_GT(n[scenes::SurfaceClass::Ceiling], 1000u);
    EXPECT_GT(n[scenes::SurfaceClass::Wall], 1000u);
    EXPECT_GT(n[scenes::SurfaceClass::StairTread], 50u);
    EXPECT_GT(n[scenes::SurfaceClass::StairRiser], 5u); // 1 m² of risers among ~250 m² of room
}

TEST(MeshScene, StationInsideASolidIsAnError) {
    host::Context ctx;
    const auto p = writeFile("room2.obj", roomObj());
    scenes::MeshSceneConfig cfg;
    cfg.stations = {{6.42, 1.6, 0.25}}; // inside the second step
    auto s = scenes::loadMeshScene(ctx, cfg, p);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(s.error().message.find("inside"), std::string::npos) << s.error().message;
}
