// The built-in scenes. Coordinates in metres; every number that the truth reports comes from here.
#include "scenes.h"

#include <cmath>

namespace scenes {
namespace {

WallSpec wall(std::string name, glm::dvec2 a, glm::dvec2 b, double t, double z0, double z1, int storey = 0,
              std::vector<OpeningSpec> ops = {}) {
    WallSpec w;
    w.name = std::move(name);
    w.storey = storey;
    w.from = a;
    w.to = b;
    w.thickness = t;
    w.z0 = z0;
    w.z1 = z1;
    w.openings = std::move(ops);
    return w;
}

OpeningSpec door(std::string name, double at, double width, double threshold, std::vector<int> connects,
                 std::string kind = "door") {
    OpeningSpec o;
    o.name = std::move(name);
    o.kind = std::move(kind);
    o.at = at;
    o.width = width;
    o.threshold = threshold;
    o.connects = std::move(connects);
    return o;
}

FurnitureSpec furniture(std::string name, std::string kind, int id, Rect r, double height, double baseZ = 0) {
    FurnitureSpec f;
    f.name = std::move(name);
    f.kind = std::move(kind);
    f.surfaceId = id;
    f.rect = r;
    f.height = height;
    f.baseZ = baseZ;
    return f;
}

RouteNeeds route(std::string via, double minWidth, double maxStep, bool stairs = false, double slopeDeg = 0) {
    return {std::move(via), stairs, minWidth, maxStep, slopeDeg};
}

double slopeDeg(double rise, double run) {
    return std::atan(rise / run) * 180.0 / M_PI;
}

void exteriorWalls(SceneDescription& d, double x1, double y1, double z0, double z1) {
    d.walls.push_back(wall("exterior south", {0, 0}, {x1, 0}, 0.3, z0, z1));
    d.walls.push_back(wall("exterior north", {0, y1}, {x1, y1}, 0.3, z0, z1));
    d.walls.push_back(wall("exterior west", {0, 0}, {0, y1}, 0.3, z0, z1));
    d.walls.push_back(wall("exterior east", {x1, 0}, {x1, y1}, 0.3, z0, z1));
}

/// An office storey with an L-shaped corridor turning twice, four rooms with doors and thresholds, a closed store
/// room, a staircase with a landing up to a mezzanine above room D, furniture, columns, a cable protector, a
/// 0.70 m passage and an interior window. 28 m × 14 m.
SceneDescription office(double stepDeg) {
    SceneDescription d;
    d.name = "office";
    d.description = "office storey: L corridor with two corners, rooms A-D with doors and thresholds, store, "
                    "staircase to a mezzanine, furniture, columns, cable bump, 0.70 m passage";
    d.storeys = {{"ground", 0.0, 3.0}, {"mezzanine", 3.2, 2.8}};
    auto floor = [&](int id, std::string name, std::string kind, int storey, double z, std::vector<Rect> r) {
        FloorSpec f;
        f.id = id, f.name = std::move(name), f.kind = std::move(kind), f.storey = storey, f.z = z,
        f.rects = std::move(r);
        d.floors.push_back(f);
    };
    // 1. Floors: the corridor's three legs, the rooms, the store, the mezzanine and the upper landing.
    floor(1, "corridor", "corridor", 0, 0.0,
          {{0.15, 5.075, 15.925, 6.925}, {14.075, 6.925, 15.925, 13.85}, {15.925, 12.075, 20.0, 13.85}});
    floor(2, "room A", "room", 0, 0.0, {{0.15, 0.15, 6.925, 4.925}});
    floor(3, "room B", "room", 0, 0.0, {{7.075, 0.15, 15.925, 4.925}});
    floor(4, "room C", "room", 0, 0.0, {{0.15, 7.075, 13.925, 13.85}});
    floor(5, "room D", "room", 0, 0.0, {{16.075, 2.575, 27.85, 11.925}, {16.075, 0.15, 25.425, 2.575}});
    floor(6, "store", "store", 0, 0.0, {{25.575, 0.15, 27.85, 2.425}});
    floor(7, "mezzanine", "mezzanine", 1, 3.2, {{16.075, 0.15, 27.85, 11.925}});
    floor(8, "upper landing", "landing", 1, 3.2, {{26.24, 12.075, 27.85, 13.85}});

    // 2. Ceilings: over the ground rooms and corridor at 3.0 m, a roof over the mezzanine and stair well at 6.0 m
    //    (the mezzanine slab is room D's ceiling).
    d.ceilings.push_back({0, 3.0, 0.2, {{0.15, 0.15, 15.925, 13.85}, {15.925, 12.075, 20.075, 13.85}}});
    d.ceilings.push_back({1, 6.0, 0.2, {{15.925, 0.15, 27.85, 13.85}}});

    // 3. Walls. Exterior 0.3 m full height; interior 0.15 m.
    exteriorWalls(d, 28, 14, -0.2, 6.2);
    const double g0 = -0.2, g1 = 3.0;
    d.walls.push_back(wall("W1 rooms A/B | corridor", {0, 5}, {16, 5}, 0.15, g0, g1, 0,
                           {door("door A", 3.0, 0.9, 0.02, {2, 1}), door("door B", 11.0, 0.9, 0.015, {3, 1})}));
    d.walls.push_back(wall("W2 room A | room B", {7, 0}, {7, 5}, 0.15, g0, g1, 0,
                           {door("narrow passage A-B", 2.5, 0.70, 0.0, {2, 3}, "passage")}));
    OpeningSpec window = door("interior window C", 10.5, 1.5, 0.0, {}, "window");
    window.bottom = 1.0, window.top = 2.0;
    d.walls.push_back(wall("W3 corridor | room C", {0, 7}, {14, 7}, 0.15, g0, g1, 0,
                           {door("door C", 6.0, 1.0, 0.03, {4, 1}), window}));
    d.walls.push_back(wall("W4 room C | corridor", {14, 7}, {14, 14}, 0.15, g0, g1));
    d.walls.push_back(
        wall("W5 corridor | room D", {16, 0}, {16, 12}, 0.15, g0, g1, 0, {door("door D", 9.0, 0.9, 0.01, {5, 1})}));
    d.walls.push_back(wall("W6 room D | stairs", {16, 12}, {28, 12}, 0.15, g0, g1));
    d.walls.push_back(wall("W7 store", {25.5, 0}, {25.5, 2.5}, 0.15, g0, g1));
    d.walls.push_back(wall("W8 store", {25.5, 2.5}, {28, 2.5}, 0.15, g0, g1));
    OpeningSpec gap = door("mezzanine opening", 11.0, 1.5, 0.0, {7, 8}, "opening");
    d.walls.push_back(wall("W9 mezzanine west", {16, 0}, {16, 12}, 0.15, 3.0, 6.0, 1));
    d.walls.push_back(wall("W6b mezzanine | stair well", {16, 12}, {28, 12}, 0.15, 3.0, 6.0, 1, {gap}));
    d.walls.push_back(wall("W10 bulkhead over corridor", {20, 12}, {20, 14}, 0.15, 3.0, 6.0, 1));

    // 4. The staircase: 20 risers of 0.16 m, treads 0.28 m, a 1.2 m landing at 1.6 m.
    StairSpec st;
    st.name = "main stairs";
    st.dir = Dir::PosX;
    st.start = 20.0;
    st.across0 = 12.075, st.across1 = 13.85;
    st.riser = 0.16, st.tread = 0.28;
    st.flights = {10, 10};
    st.landingLength = 1.2;
    st.firstSurfaceId = 20;
    d.stairs.push_back(st);

    // 5. Furniture, columns and a cable protector across the corridor.
    d.furniture = {furniture("desk A", "table", 100, {1.0, 0.6, 2.6, 1.4}, 0.74),
                   furniture("cabinet A", "box", 101, {5.8, 0.3, 6.8, 0.8}, 1.8),
                   furniture("table B", "table", 102, {9.5, 1.5, 11.5, 2.5}, 0.74),
                   furniture("shelf B", "box", 103, {14.9, 0.3, 15.8, 3.0}, 2.0),
                   furniture("meeting table C", "table", 104, {4.0, 9.5, 7.0, 11.0}, 0.74),
                   furniture("desk C", "table", 105, {10.0, 12.6, 11.6, 13.4}, 0.74),
                   furniture("cabinet C", "box", 106, {0.3, 12.9, 1.5, 13.7}, 1.2),
                   furniture("boxes D", "box", 107, {22.0, 5.0, 23.2, 6.0}, 0.9),
                   furniture("workbench D", "table", 108, {17.0, 1.0, 19.0, 1.8}, 0.9),
                   furniture("mezzanine desk", "table", 109, {20.0, 4.0, 21.6, 4.8}, 0.74, 3.2)};
    d.columns = {{"column C1", {2.5, 9.0}, 0.2, true, -0.2, 3.0},
                 {"column C2", {11.5, 9.0}, 0.2, false, -0.2, 3.0},
                 {"column D1", {21.0, 8.0}, 0.25, true, -0.2, 3.0}};
    d.barriers = {{"cable protector", "cable", {8.96, 5.075, 9.04, 6.925}, 0.0, 0.015, 1}};

    // 6. Scanner stations 1.5 m above each floor, and the stairs' set-ups placed so every tread, the landing and the
    //    upper landing are seen from above outside each station's blind cone (nothing below −60°, a disc of radius
    //    (z_scanner − z) / tan 60° at height z). S12, 1.5 m over the landing, sees the first flight's lower treads and
    //    the second's first ones, but its cone covers the first flight's top tread (1.44 m, x 22.24–22.52) and the
    //    landing's middle and back. S16, 0.6 m over the landing at x 22.9, clears that tread's middle (cone edge
    //    x 22.46 at 1.44 m, inside the strip the landing's riser shades) and sees the landing's back up to the second
    //    flight's first riser, which shades it from the upper landing; S15 sees the landing's middle (in S12's and
    //    S16's cones) from above. S15 stands 1.7 m over the upper landing, 1.06 m back from the top riser: its cone
    //    (r 1.07 m at the top tread, 3.04 m) misses the tread but for its back centimetre, and covers the upper
    //    landing where the descents' first stance feet stand (r 0.98 m). S17, 1.5 m over the mezzanine 1.1 m short of
    //    its opening, sees that part of the upper landing through the opening. The scenes' test_station_coverage
    //    checks the placement.
    d.scanner.azStepDeg = stepDeg;
    d.scanner.elStepDeg = stepDeg;
    const glm::dvec3 stations[] = {{4.5, 3.0, 1.5},  {12.5, 3.0, 1.5}, {2.0, 11.0, 1.5},  {9.0, 8.5, 1.5},
                                   {3.5, 6.0, 1.5},  {12.0, 6.0, 1.5}, {15.0, 10.0, 1.5}, {17.5, 13.0, 1.5},
                                   {19.0, 5.0, 1.5}, {24.0, 9.0, 1.5}, {26.7, 1.3, 1.5},  {23.1, 12.96, 3.1},
                                   {19.0, 8.0, 4.7}, {25.0, 4.0, 4.7}, {27.3, 13.0, 4.9}, {22.9, 12.96, 2.2},
                                   {27.0, 10.9, 4.7}};
    int k = 0;
    for (auto p : stations) {
        ++k;
        d.stations.push_back({"S" + std::to_string(k), p, std::fmod(37.0 * k, 360.0)});
    }

    // 7. Start/goal pairs with known answers.
    d.pairs = {
        {"room A to room C", {4.0, 2.0, 0}, {2.5, 11.5, 0}, true, "", {route("door A, corridor, door C", 0.9, 0.03)}},
        {"room A to room B",
         {4.0, 2.0, 0},
         {12.0, 2.0, 0},
         true,
         "",
         {route("narrow passage A-B", 0.70, 0.0), route("door A, corridor, door B", 0.9, 0.02)}},
        {"corridor to mezzanine",
         {3.0, 6.0, 0},
         {22.0, 8.0, 3.2},
         true,
         "",
         {route("corridor, main stairs, upper landing, mezzanine opening", 1.5, 0.015, true)}},
        {"room D to mezzanine above it",
         {20.0, 9.0, 0},
         {22.0, 8.0, 3.2},
         true,
         "",
         {route("door D, corridor, main stairs, mezzanine opening", 0.9, 0.01, true)}},
        {"room C to room D", {8.0, 12.0, 0}, {24.0, 7.0, 0}, true, "", {route("door C, corridor, door D", 0.9, 0.03)}},
        {"corridor to closed store",
         {12.0, 6.0, 0},
         {26.7, 1.3, 0},
         false,
         "the store room has no door: no way leads into it",
         {}},
    };
    return d;
}

/// A hall with two raised platforms (0.5 m), one reached by a 1:12 ramp, one by a 1:6 ramp, and a cable.
SceneDescription ramps() {
    SceneDescription d;
    d.name = "ramps";
    d.description = "hall with a 1:12 ramp and a 1:6 ramp up to two 0.5 m platforms, and a cable across the floor";
    d.storeys = {{"ground", 0.0, 3.0}};
    auto floor = [&](int id, std::string name, std::string kind, double z, double th, std::vector<Rect> r) {
        FloorSpec f;
        f.id = id, f.name = std::move(name), f.kind = std::move(kind), f.z = z, f.thickness = th,
        f.rects = std::move(r);
        d.floors.push_back(f);
    };
    floor(1, "hall", "room", 0.0, 0.2,
          {{0.15, 0.15, 8.0, 9.85},
           {8.0, 0.15, 14.0, 0.5},
           {8.0, 1.7, 11.0, 9.85},
           {11.0, 1.7, 14.0, 8.0},
           {11.0, 9.2, 14.0, 9.85},
           {14.0, 4.0, 19.85, 6.0}});
    floor(2, "platform south (1:12)", "platform", 0.5, 0.7, {{14.0, 0.15, 19.85, 4.0}});
    floor(4, "platform north (1:6)", "platform", 0.5, 0.7, {{14.0, 6.0, 19.85, 9.85}});
    d.ramps.push_back({3, "ramp 1:12", 0, {8.0, 0.5, 14.0, 1.7}, Dir::PosX, 0.0, 0.5, 0.0});
    d.ramps.push_back({5, "ramp 1:6", 0, {11.0, 8.0, 14.0, 9.2}, Dir::PosX, 0.0, 0.5, 0.0});
    d.ceilings.push_back({0, 3.0, 0.2, {{0.15, 0.15, 19.85, 9.85}}});
    exteriorWalls(d, 20, 10, -0.2, 3.0);
    d.barriers = {{"cable", "cable", {4.0, 0.15, 4.08, 9.85}, 0.0, 0.02, 1}};
    d.furniture = {furniture("bench", "box", 10, {1.0, 8.8, 3.0, 9.4}, 0.45)};
    d.scanner.azStepDeg = d.scanner.elStepDeg = 1.5;
    d.stations = {{"S1", {3, 5, 1.5}, 0},
                  {"S2", {10, 5, 1.5}, 40},
                  {"S3", {17, 5, 1.5}, 80},
                  {"S4", {17, 2, 2.0}, 120},
                  {"S5", {17, 8, 2.0}, 160}};
    const double gentle = slopeDeg(0.5, 6.0), steep = slopeDeg(0.5, 3.0);
    d.pairs = {
        {"hall to platform by the 1:12 ramp",
         {2, 5, 0},
         {17, 2, 0.5},
         true,
         "",
         {route("cable, ramp 1:12", 10, 0.02, false, gentle)}},
        {"hall to platform by the 1:6 ramp",
         {2, 5, 0},
         {17, 8, 0.5},
         true,
         "",
         {route("cable, ramp 1:6", 10, 0.02, false, steep)}},
        {"hall east to the 1:12 platform",
         {12, 5, 0},
         {17, 2, 0.5},
         true,
         "",
         {route("ramp 1:12", 10, 0.0, false, gentle)}},
        {"platform to platform",
         {17, 2, 0.5},
         {17, 8, 0.5},
         true,
         "",
         {route("ramp 1:12, hall, ramp 1:6", 10, 0.0, false, steep)}},
    };
    return d;
}

/// Three rooms in a row: a 0.70 m passage (narrower than 0.80 m) and a 1.0 m door with a 2 cm threshold.
SceneDescription narrow() {
    SceneDescription d;
    d.name = "narrow";
    d.description = "three rooms: L and R joined only by a 0.70 m passage, R and S by a 1.0 m door with a 2 cm "
                    "threshold; a cable in R";
    d.storeys = {{"ground", 0.0, 2.8}};
    auto floor = [&](int id, std::string name, std::vector<Rect> r) {
        FloorSpec f;
        f.id = id, f.name = std::move(name), f.rects = std::move(r);
        d.floors.push_back(f);
    };
    floor(1, "room L", {{0.15, 0.15, 4.925, 5.85}});
    floor(2, "room R", {{5.075, 0.15, 9.925, 5.85}});
    floor(3, "room S", {{10.075, 0.15, 14.85, 5.85}});
    d.ceilings.push_back({0, 2.8, 0.2, {{0.15, 0.15, 14.85, 5.85}}});
    exteriorWalls(d, 15, 6, -0.2, 2.8);
    d.walls.push_back(wall("W1 L | R", {5, 0}, {5, 6}, 0.15, -0.2, 2.8, 0,
                           {door("narrow passage L-R", 3.0, 0.70, 0.0, {1, 2}, "passage")}));
    d.walls.push_back(wall("W2 R | S", {10, 0}, {10, 6}, 0.15, -0.2, 2.8, 0, {door("door S", 3.0, 1.0, 0.02, {3, 2})}));
    d.barriers = {{"cable", "cable", {7.46, 0.15, 7.54, 5.85}, 0.0, 0.012, 2}};
    d.furniture = {furniture("table L", "table", 10, {1.0, 4.0, 2.6, 4.8}, 0.74)};
    d.columns = {{"column S", {12.5, 4.5}, 0.2, true, -0.2, 2.8}};
    d.scanner.azStepDeg = d.scanner.elStepDeg = 1.2;
    d.stations = {{"S1", {2.5, 2.0, 1.5}, 0}, {"S2", {7.0, 4.0, 1.5}, 45}, {"S3", {12.5, 2.0, 1.5}, 90}};
    d.pairs = {
        {"room L to room R", {2.5, 1.0, 0}, {8.5, 1.0, 0}, true, "", {route("narrow passage L-R, cable", 0.70, 0.012)}},
        {"room R to room S", {8.5, 1.0, 0}, {12.5, 2.5, 0}, true, "", {route("door S", 1.0, 0.02)}},
        {"room L to room S",
         {2.5, 1.0, 0},
         {13.5, 1.0, 0},
         true,
         "",
         {route("narrow passage L-R, cable, door S", 0.70, 0.02)}},
    };
    return d;
}

/// Headroom, a long ramp and open risers: a hall under a 3.0 m ceiling crossed by two low beams (undersides 1.95 m:
/// below ADA's 2.03 m; 2.10 m: above it, below DIN's 2.20 m), a 7.2 m ramp at 1:20 (0.36 m rise) to a platform,
/// longer than DIN's 6 m run, and an open-riser stair of three 0.12 m risers up to the platform. 14 m x 6 m.
SceneDescription details() {
    SceneDescription d;
    d.name = "details";
    d.description = "hall with two low beams (1.95 m and 2.10 m clear) and a 7.2 m ramp at 1:20 to a platform";
    d.storeys = {{"ground", 0.0, 3.0}};
    auto floor = [&](int id, std::string name, std::string kind, double z, double th, std::vector<Rect> r) {
        FloorSpec f;
        f.id = id, f.name = std::move(name), f.kind = std::move(kind), f.z = z, f.thickness = th,
        f.rects = std::move(r);
        d.floors.push_back(f);
    };
    floor(1, "hall", "room", 0.0, 0.2, {{0.15, 0.15, 13.85, 3.2}, {0.15, 3.2, 12.2, 4.4}, {0.15, 4.4, 5.0, 5.85}});
    floor(3, "platform", "platform", 0.36, 0.56, {{12.2, 3.2, 13.85, 5.85}});
    d.ramps.push_back({2, "ramp 1:20", 0, {5.0, 4.4, 12.2, 5.85}, Dir::PosX, 0.0, 0.36, 0.0});
    d.ceilings.push_back({0, 3.0, 0.2, {{0.15, 0.15, 13.85, 5.85}}});
    // The beams hang from the ceiling across the hall's west part.
    d.ceilings.push_back({0, 1.95, 1.05, {{2.0, 0.15, 2.4, 5.85}}});
    d.ceilings.push_back({0, 2.10, 0.9, {{3.6, 0.15, 4.0, 5.85}}});
    exteriorWalls(d, 14, 6, -0.2, 3.0);
    // Three 0.12 m risers up to the platform's south edge, open (slabs 40 mm thick with nothing below them): the
    // first two are open, the top one is the platform's edge.
    StairSpec st;
    st.name = "open stair";
    st.dir = Dir::PosY;
    st.start = 2.64;
    st.across0 = 12.4, st.across1 = 13.6;
    st.riser = 0.12, st.tread = 0.28;
    st.flights = {3};
    st.firstSurfaceId = 30;
    st.openRisers = true;
    d.stairs.push_back(st);
    d.scanner.azStepDeg = d.scanner.elStepDeg = 0.8;
    d.stations = {{"S1", {1.0, 3.0, 1.5}, 0},    {"S2", {3.0, 2.0, 1.5}, 40},    {"S3", {6.5, 2.5, 1.5}, 80},
                  {"S4", {11.0, 2.0, 1.5}, 120}, {"S5", {13.0, 4.5, 1.86}, 160}, {"S6", {13.0, 1.2, 1.5}, 200}};
    d.pairs = {{"hall to platform by the ramp",
                {1.0, 1.0, 0},
                {13.0, 4.5, 0.36},
                true,
                "",
                {route("under both beams, ramp 1:20", 10, 0.0, false, slopeDeg(0.36, 7.2))}}};
    return d;
}

/// Edges below the other presets' voxels: a 3 m x 2 m floor (low walls, no ceiling) with two 12 mm strips across
/// it, one bevelled 1:3 along both sides (a 36 mm run, within ADA 303.3's 1:2), one with vertical edges (ADA: above
/// 6.4 mm an edge must be bevelled), scanned from 1 m up at 0.12 degree steps with 1 mm range noise (a phase
/// scanner at short range) so that 5 mm voxels are filled.
SceneDescription bevels() {
    SceneDescription d;
    d.name = "bevels";
    d.description = "3 m x 2 m floor with a 12 mm strip bevelled 1:3 and a 12 mm strip with vertical edges";
    d.storeys = {{"ground", 0.0, 3.0}};
    FloorSpec f;
    f.id = 1, f.name = "floor", f.rects = {{0.1, 0.1, 2.9, 1.9}};
    d.floors.push_back(f);
    exteriorWalls(d, 3, 2, -0.2, 0.3);
    d.barriers = {{"bevelled strip", "threshold", {0.9, 0.3, 0.96, 1.7}, 0.0, 0.012, 1, 0.036},
                  {"vertical strip", "threshold", {2.04, 0.3, 2.1, 1.7}, 0.0, 0.012, 1, 0.0}};
    d.scanner.azStepDeg = d.scanner.elStepDeg = 0.12;
    d.scanner.elMaxDeg = 10; // nothing above: no ceiling
    d.scanner.noiseSigma = 0.001;
    d.stations = {{"S1", {1.5, 1.0, 1.0}, 0}};
    return d;
}

} // namespace

std::vector<PresetInfo> listPresets() {
    return {
        {"office", "office storey, L corridor, 4 rooms, stairs to a mezzanine (default)", 7900000},
        {"office-small", "the office scanned coarsely, for tests", 150000},
        {"ramps", "hall with a 1:12 and a 1:6 ramp to two platforms", 120000},
        {"narrow", "three rooms, a 0.70 m passage and a thresholded door", 100000},
        {"details", "hall with two low beams, a 7.2 m ramp and an open-riser stair (headroom, DIN run length)", 510000},
        {"bevels", "a floor with a bevelled and a vertical 12 mm strip, scanned for 5 mm voxels", 870000}};
}

host::Result<SceneDescription> presetDescription(const std::string& name) {
    if (name == "office") return office(0.34);
    if (name == "office-small") {
        auto d = office(2.4);
        d.name = "office-small";
        // The coarse scan keeps the fifteen stations it was first made with: the tests' figures on it come from that
        // scan, and at 2.4° steps a tread gets about 1/50 of the office's returns from any placement.
        d.stations.resize(15);
        d.stations.back().position = {27.0, 13.0, 4.7};
        return d;
    }
    if (name == "ramps") return ramps();
    if (name == "narrow") return narrow();
    if (name == "details") return details();
    if (name == "bevels") return bevels();
    std::string known;
    for (const auto& p : listPresets()) known += (known.empty() ? "" : ", ") + p.name;
    return host::Error::badInput("unknown scene '" + name + "' (presets: " + known + "; or give a .json file)");
}

} // namespace scenes
