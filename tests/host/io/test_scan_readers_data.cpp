// The PCD reader on the real PCL room scan (label data).
#include "io/scan_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

TEST(ScanReaderData, PclRoomScanReadsWithViewpointAtOrigin) {
    const auto path = testsupport::dataFile("scans/pcl_room/room_scan1.pcd");
    WS_REQUIRE_DATA(path);
    host::ReadReport rep;
    auto c = host::readScan(path, &rep);
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(rep.pointsRead, 112586u);  // the count given in the data README
    EXPECT_GT(c->size(), 100000u);
    ASSERT_EQ(c->scannerOrigins.size(), 1u);
    EXPECT_EQ(c->scannerOrigins[0], glm::dvec3(0.0));
    float zMin = 1e9f, zMax = -1e9f;
    for (const auto& p : c->positions) {
        zMin = std::min(zMin, p.z + float(c->origin.z));
        zMax = std::max(zMax, p.z + float(c->origin.z));
    }
    EXPECT_LT(zMin, -1.2f) << "the floor lies near z = -1.35 m";
    EXPECT_GT(zMax, 1.5f) << "the ceiling lies near z = 1.6 m";
}
