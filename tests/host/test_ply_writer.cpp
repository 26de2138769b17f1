// The PLY writer: header property names and types that CloudCompare and Open3D read, and the binary body.
#include "io/ply_writer.h"
#include "io/scan_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

TEST(PlyWriter, FloatCloudWithAllProperties) {
    host::PointCloud c;
    c.positions = {{1, 2, 3}, {4, 5, 6}};
    c.normals = {{0, 0, 1}, {1, 0, 0}};
    c.intensity = {0.5f, 0.25f};
    c.colour = {{255, 0, 0}, {0, 255, 0}};
    c.label = {1, 5};
    c.labelId = {7, 1003};
    c.station = {0, 1};
    auto b = host::encodePly(c);
    ASSERT_TRUE(b.ok());
    const std::string& s = *b;
    const std::string header = s.substr(0, s.find("end_header\n") + 11);
    for (const char* p :
         {"format binary_little_endian 1.0", "element vertex 2", "property float x", "property float nx",
          "property float intensity", "property uchar red", "property ushort scalar_label",
          "property int scalar_instance", "property ushort scalar_station"})
        EXPECT_NE(header.find(p), std::string::npos) << p;
    const size_t stride = 12 + 12 + 4 + 3 + 2 + 4 + 2;
    ASSERT_EQ(s.size(), header.size() + 2 * stride);
    float y;
    std::memcpy(&y, s.data() + header.size() + stride + 4, 4);
    EXPECT_EQ(y, 5.0f);
    int32_t inst;
    std::memcpy(&inst, s.data() + header.size() + stride + 12 + 12 + 4 + 3 + 2, 4);
    EXPECT_EQ(inst, 1003);
}

TEST(PlyWriter, OffsetGivesDoubles) {
    host::PointCloud c;
    c.origin = {500000, 5000000, 100};
    c.positions = {{0.25f, 0.5f, 1.0f}};
    auto b = host::encodePly(c).value();
    EXPECT_NE(b.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos);
    double v[3];
    std::memcpy(v, b.data() + b.find("end_header\n") + 11, 24);
    EXPECT_EQ(v[0], 500000.25);
    EXPECT_EQ(v[1], 5000000.5);
    EXPECT_EQ(v[2], 101.0);
}

TEST(PlyWriter, MismatchedArrayAndUnwritablePathAreErrors) {
    host::PointCloud c;
    c.positions = {{0, 0, 0}, {1, 1, 1}};
    c.label = {1};
    auto r = host::encodePly(c);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("label"), std::string::npos);
    c.label.clear();
    auto w = host::writePly("/nonexistent-dir/x.ply", c);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("/nonexistent-dir/x.ply"), std::string::npos);
}

TEST(PlyWriter, ScannerStationsSurviveAWriteAndARead) {
    // The stations' positions travel as header comments and each point's station as a property, so a model built
    // from a written scan knows where each point was seen from (normal orientation, the floor under a scanner).
    host::PointCloud c;
    c.origin = {100, 200, 0};
    c.positions = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
    c.scannerOrigins = {{101, 201, 1.5}, {110, 205, 1.5}};
    c.station = {1, 0, 1};
    const auto path = testsupport::scratchDir("ply_stations") / "two_stations.ply";
    ASSERT_TRUE(host::writePly(path, c).ok());
    auto back = host::readScan(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_EQ(back->scannerOrigins.size(), 2u);
    EXPECT_EQ(back->scannerOrigins[1], glm::dvec3(110, 205, 1.5));
    EXPECT_EQ(back->station, (std::vector<uint16_t>{1, 0, 1}));

    // A station index past the listed origins names the file and the point.
    c.station = {1, 0, 2};
    ASSERT_TRUE(host::writePly(path, c).ok());
    auto bad = host::readScan(path);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("two_stations.ply: point 2 names station 2"), std::string::npos)
        << bad.error().message;
}

TEST(PlyWriter, AMalformedScannerOriginCommentIsAClearError) {
    const auto path = testsupport::scratchDir("ply_stations") / "bad_origin.ply";
    {
        std::ofstream f(path);
        f << "ply\nformat ascii 1.0\ncomment scanner_origin 0 1.0 2.0\nelement vertex 1\nproperty float x\n"
             "property float y\nproperty float z\nend_header\n0 0 0\n";
    }
    auto r = host::readScan(path);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("bad_origin.ply: header line 3: bad scanner_origin comment"), std::string::npos)
        << r.error().message;
}
