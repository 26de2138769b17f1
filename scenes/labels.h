#pragma once
// Ground-truth classes of simulated scan points. Stored per point as the PLY property `scalar_label` (ushort) and in
// host::PointCloud::label; the values are part of the file format and never change meaning.

#include <cstdint>
#include <optional>
#include <string_view>

namespace scenes {

enum class SurfaceClass : uint16_t {
    Other = 0,         ///< anything else (roof tops, hidden faces, unclassified mesh faces)
    Floor = 1,         ///< walk surface: floors of rooms, corridors, platforms, mezzanines
    StairTread = 2,    ///< walk surface: the horizontal part of a step
    StairRiser = 3,    ///< the vertical part of a step
    Ramp = 4,          ///< walk surface: a sloped floor
    Wall = 5,          ///< walls, door jambs, slab edges, window sills
    Ceiling = 6,       ///< down-facing surfaces overhead
    FurnitureTop = 7,  ///< up-facing tops of tables and cabinets (horizontal but not for walking)
    FurnitureSide = 8, ///< sides, legs and undersides of furniture
    Barrier = 9,       ///< small floor barriers: door thresholds, cable protectors
    Column = 10,       ///< free-standing columns
    Landing = 11,      ///< walk surface: a stair landing
};

constexpr uint16_t CLASS_COUNT = 12;

/// Short lowercase name ("floor", "stair_tread", ...), used in JSON and messages.
std::string_view className(SurfaceClass c);
std::optional<SurfaceClass> classFromName(std::string_view name);

/// A person walks on it: floor, stair tread, landing, ramp.
constexpr bool isWalkClass(SurfaceClass c) {
    return c == SurfaceClass::Floor || c == SurfaceClass::StairTread || c == SurfaceClass::Ramp ||
           c == SurfaceClass::Landing;
}

/// Instance ids (PLY `scalar_instance`, PointCloud::labelId): walk surfaces and furniture tops carry their truth
/// surface id (1 .. OBJECT_ID_BASE-1); walls, columns, barriers and furniture pieces carry an object id from
/// OBJECT_ID_BASE up; 0 means none.
constexpr int32_t OBJECT_ID_BASE = 1000;

} // namespace scenes
