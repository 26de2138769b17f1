// The scan readers on lying headers and other bad input: counts checked against the bytes before any allocation,
// values echoed escaped, folders and unknown LAS formats named as what they are, and the warnings of georeferenced
// input (float32 precision, a PCD VIEWPOINT far from the points).
#include "io/scan_reader.h"

#include "core/context.h"
#include "scan_files.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <chrono>

namespace fs = std::filesystem;
using scanfiles::Pt;

namespace {

std::vector<Pt> floorPoints(glm::dvec3 offset = {0, 0, 0}, int n = 50) {
    std::vector<Pt> pts;
    for (int i = 0; i < n; ++i) pts.push_back({offset + glm::dvec3(0.1 * (i % 10), 0.1 * (i / 10), 0.0)});
    return pts;
}

/// The reader's error for `p`: BadInput, naming the file.
std::string errorOf(const fs::path& p) {
    auto r = host::readScan(p);
    EXPECT_FALSE(r.ok()) << p;
    if (r.ok()) return {};
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput) << r.error().message;
    EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos) << r.error().message;
    return r.error().message;
}

std::vector<uint8_t> bytes(const std::string& s) {
    return {s.begin(), s.end()};
}

} // namespace

// Each header claims far more records than its file can hold. Before the fix the readers sized their arrays from the
// claim (gigabytes for 200 M, std::bad_alloc for 4e9) or cast 1e30 to size_t (undefined behaviour).
TEST(ScanReaderCounts, LyingHeaderCountsAreRefusedBeforeAnyAllocation) {
    const auto dir = testsupport::scratchDir("reader-counts");
    const std::string body(4096, '\0');
    struct Case {
        std::string file, content, expect;
    };
    const std::string plyHead = "ply\nformat binary_little_endian 1.0\nelement vertex ";
    const std::string props = "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    const std::string pcdHead = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
    std::string lzf = pcdHead + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary_compressed\n";
    // compressed 4096 bytes, uncompressed 200 M × 12 bytes = 2.4e9 (fits the uint32 field, the LZF cannot expand so)
    std::string lzf200 = pcdHead + "WIDTH 200000000\nHEIGHT 1\nPOINTS 200000000\nDATA binary_compressed\n";
    const uint32_t sizes[2] = {4096, 2400000000u};
    lzf200.append(reinterpret_cast<const char*>(sizes), 8);
    const std::vector<Case> cases = {
        {"v200m.ply", plyHead + "200000000" + props + body, "the header says 200000000 vertices"},
        {"v4e9.ply", plyHead + "4000000000" + props + body, "the header says 4000000000 vertices"},
        {"v4e9_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000" + props + "1 2 3\n",
         "the header says 4000000000 vertices"},
        {"faces.ply",
         "ply\nformat binary_little_endian 1.0\nelement face 1000000000000\nproperty uchar flag\nelement vertex 1" +
             props + body,
         "records of element 'face'"},
        {"p200m.pcd", pcdHead + "WIDTH 200000000\nHEIGHT 1\nPOINTS 200000000\nDATA binary\n" + body,
         "the header says 200000000 points"},
        {"p4e9_ascii.pcd", pcdHead + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA ascii\n1 2 3\n",
         "the header says 4000000000 points"},
        {"p4e9_lzf.pcd", lzf + body, "does not match"},
        {"p200m_lzf.pcd", lzf200 + body, "expand to at most"},
        {"wh.pcd", pcdHead + "WIDTH 1000000000000\nHEIGHT 1000000000000\nDATA ascii\n1 2 3\n", "WIDTH × HEIGHT"},
        {"huge.pts", "1000000000000\n1 2 3\n", "the header says 1000000000000 points (count line)"},
        {"e30.pts", "1e30\n1 2 3\n", "the header says 1e+30 points (count line)"},
    };
    for (const auto& c : cases) {
        scanfiles::writeBytes(dir / c.file, bytes(c.content));
        const auto t0 = std::chrono::steady_clock::now();
        const std::string e = errorOf(dir / c.file);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_NE(e.find(c.expect), std::string::npos) << c.file << ": " << e;
        EXPECT_LT(s, 1.0) << c.file << ": refused from the header, without reading a claimed 200 M records";
    }
}

TEST(ScanReaderCounts, HonestFilesStillRead) {
    // A count that matches its data, at the smallest records the checks allow (ascii "0 0 0" lines, no final newline).
    const auto dir = testsupport::scratchDir("reader-counts-ok");
    scanfiles::writeText(dir / "tight.ply",
                         "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n0 0 0\n1 1 1");
    scanfiles::writeText(dir / "tight.pts", "2\n0 0 0\n1 1 1");
    for (const char* f : {"tight.ply", "tight.pts"}) {
        auto c = host::readScan(dir / f);
        ASSERT_TRUE(c.ok()) << f << ": " << c.error().message;
        EXPECT_EQ(c->size(), 2u) << f;
    }
    for (std::string data : {"ascii", "binary", "binary_compressed"}) {
        scanfiles::writeBytes(dir / (data + ".pcd"), scanfiles::pcd(floorPoints(), data));
        auto c = host::readScan(dir / (data + ".pcd"));
        ASSERT_TRUE(c.ok()) << data << ": " << c.error().message;
        EXPECT_EQ(c->size(), 50u);
    }
}

TEST(ScanReaderMessages, RawBytesAreEchoedEscaped) {
    const auto dir = testsupport::scratchDir("reader-escape");
    scanfiles::writeText(dir / "esc.ply", "ply\nformat ascii 1.0\n\x1b[2J\x07keyword\nend_header\n");
    const std::string e = errorOf(dir / "esc.ply");
    EXPECT_EQ(e.find('\x1b'), std::string::npos) << "no raw escape character in the message";
    EXPECT_EQ(e.find('\x07'), std::string::npos);
    EXPECT_NE(e.find("'\\x1b[2J\\x07keyword'"), std::string::npos) << e;
    scanfiles::writeText(dir / "esc.xyz", "1 2 3\n4 5 \x1b]0;title\x07\n");
    const std::string x = errorOf(dir / "esc.xyz");
    EXPECT_EQ(x.find('\x1b'), std::string::npos) << x;
    EXPECT_NE(x.find("\\x1b]0;title\\x07"), std::string::npos) << x;
}

TEST(ScanReaderMessages, AFolderIsNamedAsAFolder) {
    const auto dir = testsupport::scratchDir("reader-folder");
    fs::create_directories(dir / "scan.ply");
    EXPECT_NE(errorOf(dir / "scan.ply").find("is a folder, not a file"), std::string::npos);
}

TEST(ScanReaderMessages, LasPointFormat99IsAnUnsupportedFormatNotCompressed) {
    const auto dir = testsupport::scratchDir("reader-las99");
    auto las = scanfiles::las(floorPoints(), 3, {0, 0, 0});
    las[104] = 99;
    scanfiles::writeBytes(dir / "f99.las", las);
    const std::string e = errorOf(dir / "f99.las");
    EXPECT_NE(e.find("unsupported point data format 99"), std::string::npos) << e;
    EXPECT_EQ(e.find("compressed"), std::string::npos) << e;
    las[104] = 3 | 0x80; // LASzip's mark stays "compressed"
    scanfiles::writeBytes(dir / "laz.las", las);
    EXPECT_NE(errorOf(dir / "laz.las").find("compressed LAS"), std::string::npos);
}

// A UTM cloud stored as float32 has lost its precision in the file itself: the read warns, naming the file and the
// spacing left; the same cloud as double, or float32 near 0, reads without a warning.
TEST(ScanReaderWarnings, Float32CoordinatesFarFromZeroWarnOfLostPrecision) {
    const auto dir = testsupport::scratchDir("reader-float32");
    const glm::dvec3 utm(500000, 5000000, 100);
    scanfiles::writeBytes(dir / "utm_float.ply", scanfiles::ply(floorPoints(utm), "binary_little_endian", false));
    scanfiles::writeBytes(dir / "utm_double.ply", scanfiles::ply(floorPoints(utm), "binary_little_endian", true));
    scanfiles::writeBytes(dir / "local_float.ply", scanfiles::ply(floorPoints(), "binary_little_endian", false));
    scanfiles::writeBytes(dir / "utm_float.pcd", scanfiles::pcd(floorPoints(utm), "binary", utm));
    for (const char* f : {"utm_float.ply", "utm_double.ply", "local_float.ply", "utm_float.pcd"}) {
        host::ReadReport rep;
        auto c = host::readScan(dir / f, &rep);
        ASSERT_TRUE(c.ok()) << f << ": " << c.error().message;
        const bool expectWarning = std::string(f).find("utm_float") == 0;
        ASSERT_EQ(rep.warnings.size(), expectWarning ? 1u : 0u) << f;
        if (expectWarning) {
            EXPECT_NE(rep.warnings[0].find(f), std::string::npos) << rep.warnings[0];
            EXPECT_NE(rep.warnings[0].find("stored as float32, which resolves only 0.5 m"), std::string::npos)
                << rep.warnings[0];
        }
    }
}

// PCL writes VIEWPOINT 0 0 0 when it does not know the scanner; for a georeferenced cloud that point is thousands of
// kilometres away and orients every normal wrongly. It is ignored with a warning; a viewpoint near the cloud is used.
TEST(ScanReaderWarnings, PcdViewpointFarFromThePointsIsIgnoredWithAWarning) {
    const auto dir = testsupport::scratchDir("reader-viewpoint");
    const glm::dvec3 utm(500000, 5000000, 100);
    scanfiles::writeBytes(dir / "far.pcd", scanfiles::pcd(floorPoints(utm), "ascii", {0, 0, 0}));
    scanfiles::writeBytes(dir / "near.pcd", scanfiles::pcd(floorPoints(utm), "ascii", utm + glm::dvec3(0, 0, 1.5)));
    host::Context ctx;
    host::ReadReport rep;
    auto far = host::readScans(ctx, {}, {{dir / "far.pcd", {}, {}}}, &rep);
    ASSERT_TRUE(far.ok()) << far.error().message;
    EXPECT_TRUE(far->scannerOrigins.empty()) << "the far viewpoint is not a station";
    // Two warnings: the fields are declared float32 (F 4) too, which PCL would read with 0.5 m spacing here.
    ASSERT_EQ(rep.warnings.size(), 2u);
    EXPECT_NE(rep.warnings[0].find("far.pcd: coordinates reach"), std::string::npos) << rep.warnings[0];
    EXPECT_NE(rep.warnings[1].find("far.pcd: VIEWPOINT 0 0 0 lies"), std::string::npos) << rep.warnings[1];
    EXPECT_NE(rep.warnings[1].find("ignored"), std::string::npos) << rep.warnings[1];
    host::ReadReport nearRep;
    auto near = host::readScans(ctx, {}, {{dir / "near.pcd", {}, {}}}, &nearRep);
    ASSERT_TRUE(near.ok()) << near.error().message;
    ASSERT_EQ(near->scannerOrigins.size(), 1u);
    EXPECT_EQ(near->scannerOrigins[0], utm + glm::dvec3(0, 0, 1.5));
    ASSERT_EQ(nearRep.warnings.size(), 1u) << "only the float32 one";
    EXPECT_EQ(nearRep.warnings[0].find("VIEWPOINT"), std::string::npos) << nearRep.warnings[0];
}
