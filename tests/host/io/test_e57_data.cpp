// The E57 reader on the reference files of ../shared/data/scans/e57 (label data): the record counts and bounds their
// XML declares, and the broken files refused with the file and the problem named.
#include "io/e57.h"
#include "io/scan_reader.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <limits>

namespace {

std::filesystem::path e57File(const std::string& name) {
    return testsupport::dataFile("scans/e57/" + name);
}

struct Box {
    glm::dvec3 lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
};

Box boundsOf(const host::RawScan& s) {
    Box b;
    for (const auto& p : s.xyz) {
        b.lo = glm::min(b.lo, p);
        b.hi = glm::max(b.hi, p);
    }
    return b;
}

/// The reader's error for `name`: BadInput naming the file, with `expect` in the message.
void expectRefused(const std::string& name, const std::string& expect) {
    const auto path = e57File(name);
    auto r = host::readScan(path);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput) << r.error().message;
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(expect), std::string::npos) << r.error().message;
}

} // namespace

// The bunny: doubles with cartesianInvalidState; every record read, and the valid points span exactly the
// cartesianBounds of its XML (the values below are the XML's).
TEST(E57Data, BunnyDoubleReadsItsRecordCountAndBounds) {
    const auto path = e57File("bunnyDouble.e57");
    WS_REQUIRE_DATA(path);
    auto info = host::readE57Info(path);
    ASSERT_TRUE(info.ok()) << info.error().message;
    ASSERT_EQ(info->size(), 1u);
    EXPECT_EQ((*info)[0].recordCount, 30571u);
    EXPECT_EQ((*info)[0].name, "bunny");
    EXPECT_FALSE((*info)[0].pose);
    auto raw = host::readScanRaw(path);
    ASSERT_TRUE(raw.ok()) << raw.error().message;
    const size_t invalid = raw->dropped.count("invalid") ? raw->dropped.at("invalid") : 0;
    EXPECT_EQ(raw->xyz.size() + invalid, 30571u);
    const Box b = boundsOf(*raw);
    // The XML's bounds are written with 17 digits: equal to the decoded doubles up to the last bit or two.
    EXPECT_NEAR(b.lo.x, -9.4688999999999995e-002, 1e-15);
    EXPECT_NEAR(b.hi.x, 6.1008999999999994e-002, 1e-15);
    EXPECT_NEAR(b.lo.y, 4.0010999999999998e-002, 1e-15);
    EXPECT_NEAR(b.hi.y, 1.8732099999999999e-001, 1e-15);
    EXPECT_NEAR(b.lo.z, -6.1872999999999997e-002, 1e-15);
    EXPECT_NEAR(b.hi.z, 5.8798999999999997e-002, 1e-15);
    EXPECT_TRUE(raw->stations.empty()) << "no pose, so no scanner position";
    host::ReadReport rep;
    auto cloud = host::readScan(path, &rep);
    ASSERT_TRUE(cloud.ok()) << cloud.error().message;
    EXPECT_EQ(rep.pointsRead, 30571u);
    EXPECT_EQ(rep.pointsKept + rep.droppedTotal(), 30571u);
}

// The coloured cubes: 7680 points of single and double floats with 8-bit colour, within the prototype's declared
// -0.5..0.5 and reaching it; colour kept, spanning the declared 0..255 limits.
TEST(E57Data, ColouredCubesFloatAndDoubleReadAllRecordsWithColour) {
    for (const char* name : {"ColouredCubeFloat.e57", "ColouredCubeDouble.e57"}) {
        SCOPED_TRACE(name);
        const auto path = e57File(name);
        WS_REQUIRE_DATA(path);
        auto info = host::readE57Info(path);
        ASSERT_TRUE(info.ok()) << info.error().message;
        ASSERT_EQ(info->size(), 1u);
        EXPECT_EQ((*info)[0].recordCount, 7680u);
        auto raw = host::readScanRaw(path);
        ASSERT_TRUE(raw.ok()) << raw.error().message;
        EXPECT_EQ(raw->xyz.size(), 7680u);
        EXPECT_TRUE(raw->dropped.empty());
        EXPECT_EQ(raw->float32Xyz, std::string(name) == "ColouredCubeFloat.e57");
        const Box b = boundsOf(*raw);
        EXPECT_EQ(b.lo, glm::dvec3(-0.5));
        EXPECT_EQ(b.hi, glm::dvec3(0.5));
        ASSERT_EQ(raw->colour.size(), 7680u);
        int lo = 255, hi = 0;
        for (const auto& c : raw->colour)
            for (int k = 0; k < 3; ++k) lo = std::min<int>(lo, c[k]), hi = std::max<int>(hi, c[k]);
        EXPECT_LT(lo, 64);
        EXPECT_GT(hi, 192);
    }
}

// las2e57's file: scaled integers (10 bits at 1 mm), 1- and 16-bit integers, 16-bit colour, and its XML's
// cartesianBounds of ±0.5 m.
TEST(E57Data, ColourRepresentationScaledIntegersAndWideColour) {
    const auto path = e57File("ColourRepresentation.e57");
    WS_REQUIRE_DATA(path);
    auto info = host::readE57Info(path);
    ASSERT_TRUE(info.ok()) << info.error().message;
    ASSERT_EQ(info->size(), 1u);
    const auto& d = (*info)[0];
    EXPECT_EQ(d.recordCount, 153u);
    ASSERT_TRUE(d.boundsMin && d.boundsMax);
    EXPECT_EQ(*d.boundsMin, glm::dvec3(-0.5));
    EXPECT_EQ(*d.boundsMax, glm::dvec3(0.5));
    EXPECT_EQ(d.fields.size(), 9u);
    auto raw = host::readScanRaw(path);
    ASSERT_TRUE(raw.ok()) << raw.error().message;
    EXPECT_EQ(raw->xyz.size(), 153u);
    const Box b = boundsOf(*raw);
    // Scaled integers of 1e-3 m: within a rounding of the declared bounds.
    for (int a = 0; a < 3; ++a) {
        EXPECT_GE(b.lo[a], -0.5 - 1e-12);
        EXPECT_LE(b.hi[a], 0.5 + 1e-12);
        EXPECT_NEAR(b.hi[a] - b.lo[a], 1.0, 1e-9) << "the points span the declared bounds";
    }
    ASSERT_EQ(raw->colour.size(), 153u);
    // Every coordinate is a whole number of millimetres.
    for (const auto& p : raw->xyz)
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[a] * 1000, std::round(p[a] * 1000), 1e-9);
}

TEST(E57Data, BrokenFilesAreRefusedNamingFileAndProblem) {
    WS_REQUIRE_DATA(e57File("bad-crc.e57"));
    expectRefused("bad-crc.e57", "page 0 (bytes 0-1023): bad CRC-32C");
    expectRefused("empty.e57", "no data3D scans");
    expectRefused("InvalidCVHeader.e57", "bad compressed-vector section header at byte 48");
    expectRefused("ZeroPoints.e57", "no points");
}
