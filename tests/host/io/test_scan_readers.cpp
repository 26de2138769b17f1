// The scan readers against files written from the format specifications (scan_files.h), bad input of each format,
// and the real PCL room scan (label data).
#include "io/scan_reader.h"
#include "io/scan_stream.h"

#include "core/context.h"
#include "scan_files.h"
#include "test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fs = std::filesystem;
using scanfiles::Pt;

namespace {

std::vector<Pt> samplePoints(glm::dvec3 offset = {0, 0, 0}) {
    std::vector<Pt> pts;
    for (int i = 0; i < 50; ++i) {
        Pt q;
        q.p = offset + glm::dvec3(0.1 * i, -0.05 * i + 1.25, 0.01 * (i % 7) - 1.3);
        q.intensity = float(i) / 64.f;
        q.rgb = {uint8_t(i), uint8_t(2 * i), uint8_t(255 - i)};
        pts.push_back(q);
    }
    return pts;
}

// Positions in world coordinates as the cloud reports them.
glm::dvec3 world(const host::PointCloud& c, size_t i) {
    return c.origin + glm::dvec3(c.positions[i]);
}

void expectSamePoints(const host::PointCloud& c, const std::vector<Pt>& pts, double tol) {
    ASSERT_EQ(c.size(), pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
        const glm::dvec3 w = world(c, i);
        for (int a = 0; a < 3; ++a) ASSERT_NEAR(w[a], pts[i].p[a], tol) << "point " << i << " axis " << a;
    }
}

std::string errorOf(const fs::path& p) {
    auto r = host::readScan(p);
    EXPECT_FALSE(r.ok()) << p;
    if (r.ok()) return {};
    EXPECT_EQ(r.error().code, host::ErrorCode::BadInput);
    EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos)
        << "the error names the file: " << r.error().message;
    return r.error().message;
}

} // namespace

TEST(PlyReader, AsciiAndBothBinaryByteOrdersFloatAndDouble) {
    auto dir = testsupport::scratchDir("reader-ply");
    const auto pts = samplePoints();
    for (std::string format : {"ascii", "binary_little_endian", "binary_big_endian"})
        for (bool dbl : {false, true}) {
            const fs::path p = dir / (format + (dbl ? "_d" : "_f") + ".ply");
            scanfiles::writeBytes(p, scanfiles::ply(pts, format, dbl));
            auto c = host::readScan(p);
            ASSERT_TRUE(c.ok()) << format << ": " << c.error().message;
            // float files carry ~1e-7 relative precision of values below 6 m; doubles are exact to float locals
            expectSamePoints(*c, pts, 1e-6);
            ASSERT_EQ(c->intensity.size(), pts.size()) << "intensity kept";
            ASSERT_EQ(c->colour.size(), pts.size()) << "colour kept";
            EXPECT_EQ(c->colour[7], pts[7].rgb);
            EXPECT_NEAR(c->intensity[9], pts[9].intensity, 1e-6);
        }
}

TEST(PlyReader, BadInput) {
    auto dir = testsupport::scratchDir("reader-ply-bad");
    const auto pts = samplePoints();
    auto good = scanfiles::ply(pts, "binary_little_endian", false);
    std::vector<uint8_t> truncated(good.begin(), good.end() - 200);
    scanfiles::writeBytes(dir / "truncated.ply", truncated);
    EXPECT_NE(errorOf(dir / "truncated.ply").find("truncated"), std::string::npos);
    scanfiles::writeBytes(dir / "count.ply", scanfiles::ply(pts, "binary_little_endian", false, 80));
    EXPECT_NE(errorOf(dir / "count.ply").find("the header says 80 vertices"), std::string::npos);
    scanfiles::writeBytes(dir / "count_ascii.ply", scanfiles::ply(pts, "ascii", false, 80));
    errorOf(dir / "count_ascii.ply");
    scanfiles::writeText(dir / "empty.ply", "");
    EXPECT_NE(errorOf(dir / "empty.ply").find("empty"), std::string::npos);
    scanfiles::writeText(dir / "magic.ply", "plx\nformat ascii 1.0\nend_header\n");
    errorOf(dir / "magic.ply");
    scanfiles::writeText(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
    EXPECT_NE(errorOf(dir / "noend.ply").find("end_header"), std::string::npos);
    scanfiles::writeText(
        dir / "noz.ply",
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
    errorOf(dir / "noz.ply");
    scanfiles::writeText(dir / "garbage.ply",
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n1 2 abc\n");
    EXPECT_NE(errorOf(dir / "garbage.ply").find("line 8"), std::string::npos);
}

// Files of several of the readers' 4 MB windows: every record decoded across the windows' seams, in every encoding;
// in ascii, blank lines between the records skipped and a bad line far into the file named by its number.
TEST(PlyReader, FilesOfSeveralWindowsReadWhole) {
    auto dir = testsupport::scratchDir("reader-ply-large");
    std::vector<Pt> pts(200000);
    for (size_t i = 0; i < pts.size(); ++i) {
        pts[i].p = {0.001 * double(i), 3 * std::sin(double(i)), 0.002 * double(i % 1000)};
        pts[i].intensity = float(i % 97) / 97.f;
        pts[i].rgb = {uint8_t(i), uint8_t(i >> 8), uint8_t(i >> 16)};
    }
    auto expectAll = [&](const fs::path& p) {
        auto c = host::readScan(p);
        ASSERT_TRUE(c.ok()) << p << ": " << c.error().message;
        expectSamePoints(*c, pts, 1e-5); // float locals up to 100 m from the origin: a half ulp is 4 µm
        ASSERT_EQ(c->colour.size(), pts.size());
        ASSERT_EQ(c->intensity.size(), pts.size());
        for (size_t i = 0; i < pts.size(); ++i) {
            ASSERT_EQ(c->colour[i], pts[i].rgb) << p << " point " << i;
            ASSERT_NEAR(c->intensity[i], pts[i].intensity, 1e-6) << p << " point " << i;
        }
    };
    for (std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        const fs::path p = dir / (format + ".ply");
        const auto bytes = scanfiles::ply(pts, format, true);
        ASSERT_GT(bytes.size(), size_t(5) << 20);
        scanfiles::writeBytes(p, bytes);
        expectAll(p);
    }
    // Blank lines (spaces, a CR) after every 999th record; and the same file with record 150,000 spoiled, whose line
    // the error must name.
    const auto ascii = scanfiles::ply(pts, "ascii", true);
    const std::string text(ascii.begin(), ascii.end());
    size_t records = 0, at = text.find("end_header\n") + 11, badLine = 0;
    std::string spaced = text.substr(0, at), spoiled;
    while (at < text.size()) {
        const size_t nl = text.find('\n', at);
        if (records == 150000) {
            badLine = size_t(std::count(spaced.begin(), spaced.end(), '\n')) + 1;
            spoiled = spaced + "1 2 abc\n";
        } else if (!spoiled.empty()) {
            spoiled += text.substr(at, nl + 1 - at);
        }
        spaced += text.substr(at, nl + 1 - at);
        at = nl + 1;
        if (++records % 999 == 0) {
            spaced += " \t \r\n";
            if (!spoiled.empty()) spoiled += " \t \r\n";
        }
    }
    scanfiles::writeText(dir / "blank.ply", spaced);
    expectAll(dir / "blank.ply");
    scanfiles::writeText(dir / "bad.ply", spoiled);
    const std::string e = errorOf(dir / "bad.ply");
    EXPECT_NE(e.find("line " + std::to_string(badLine) + ":"), std::string::npos) << e;
    EXPECT_NE(e.find("1 2 abc"), std::string::npos) << e;
}

TEST(PcdReader, AsciiBinaryAndCompressedWithViewpoint) {
    auto dir = testsupport::scratchDir("reader-pcd");
    const auto pts = samplePoints();
    for (std::string data : {"ascii", "binary", "binary_compressed"}) {
        const fs::path p = dir / (data + ".pcd");
        scanfiles::writeBytes(p, scanfiles::pcd(pts, data, {1.5, -2, 0.25}));
        auto c = host::readScan(p);
        ASSERT_TRUE(c.ok()) << data << ": " << c.error().message;
        expectSamePoints(*c, pts, 1e-6);
        ASSERT_EQ(c->scannerOrigins.size(), 1u) << "VIEWPOINT is the scanner origin";
        EXPECT_EQ(c->scannerOrigins[0], glm::dvec3(1.5, -2, 0.25));
        ASSERT_EQ(c->station.size(), pts.size());
        EXPECT_NEAR(c->intensity[3], pts[3].intensity, 1e-6);
    }
}

TEST(PcdReader, BadInput) {
    auto dir = testsupport::scratchDir("reader-pcd-bad");
    const auto pts = samplePoints();
    for (std::string data : {"binary", "binary_compressed"}) {
        auto good = scanfiles::pcd(pts, data);
        std::vector<uint8_t> cut(good.begin(), good.end() - 40);
        scanfiles::writeBytes(dir / (data + "_cut.pcd"), cut);
        EXPECT_NE(errorOf(dir / (data + "_cut.pcd")).find("truncated"), std::string::npos) << data;
        scanfiles::writeBytes(dir / (data + "_count.pcd"), scanfiles::pcd(pts, data, {0, 0, 0}, 60));
        errorOf(dir / (data + "_count.pcd"));
    }
    // Corrupt LZF: a back reference before the start of the output.
    auto good = scanfiles::pcd(pts, "binary_compressed");
    const std::string text(good.begin(), good.end());
    const size_t dataAt = text.find("DATA binary_compressed\n") + 23;
    good[dataAt + 8] = 0xE0; // ctrl: long back reference
    good[dataAt + 9] = 0x00;
    good[dataAt + 10] = 0xFF;
    scanfiles::writeBytes(dir / "corrupt.pcd", good);
    EXPECT_NE(errorOf(dir / "corrupt.pcd").find("LZF"), std::string::npos);
    scanfiles::writeText(dir / "sizes.pcd",
                         "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
    errorOf(dir / "sizes.pcd");
    scanfiles::writeText(dir / "nodata.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n");
    errorOf(dir / "nodata.pcd");
    scanfiles::writeText(dir / "empty.pcd", "");
    errorOf(dir / "empty.pcd");
}

TEST(Lzf, DecodesBackReferencesThatOverlapTheirOutput) {
    // "abc" literal, then a back reference of length 6 at distance 3: "abcabcabc".
    const uint8_t in[] = {2, 'a', 'b', 'c', (4 << 5) | 0, 2};
    auto out = host::lzfDecompress(in, sizeof in, 9);
    ASSERT_TRUE(out.ok()) << out.error().message;
    EXPECT_EQ(std::string(out->begin(), out->end()), "abcabcabc");
    EXPECT_FALSE(host::lzfDecompress(in, sizeof in, 10).ok()) << "a size mismatch is an error";
    EXPECT_FALSE(host::lzfDecompress(in, 4, 9).ok());
}

TEST(XyzReader, ColumnsCommentsHeaderAndPtsCount) {
    auto dir = testsupport::scratchDir("reader-xyz");
    const auto pts = samplePoints();
    std::string x3 = "# comment\n", x4 = "X Y Z I\n", x6, x7, pts7 = std::to_string(pts.size()) + "\n";
    for (const auto& q : pts) {
        const std::string xyz = scanfiles::fmt(q.p.x) + " " + scanfiles::fmt(q.p.y) + " " + scanfiles::fmt(q.p.z);
        const std::string rgb = std::to_string(q.rgb.r) + " " + std::to_string(q.rgb.g) + " " + std::to_string(q.rgb.b);
        x3 += xyz + "\n";
        x4 += xyz + " " + scanfiles::fmt(q.intensity) + "\n";
        x6 += scanfiles::fmt(q.p.x) + "," + scanfiles::fmt(q.p.y) + "," + scanfiles::fmt(q.p.z) + "," +
              std::to_string(q.rgb.r) + "," + std::to_string(q.rgb.g) + "," + std::to_string(q.rgb.b) + "\r\n";
        x7 += xyz + " " + scanfiles::fmt(q.intensity) + " " + rgb + "\n";
        pts7 += xyz + " " + scanfiles::fmt(q.intensity) + " " + rgb + "\n";
    }
    scanfiles::writeText(dir / "a.xyz", x3);
    scanfiles::writeText(dir / "b.txt", x4);
    scanfiles::writeText(dir / "c.xyz", x6);
    scanfiles::writeText(dir / "d.txt", x7);
    scanfiles::writeText(dir / "e.pts", pts7);
    for (const char* name : {"a.xyz", "b.txt", "c.xyz", "d.txt", "e.pts"}) {
        auto c = host::readScan(dir / name);
        ASSERT_TRUE(c.ok()) << name << ": " << c.error().message;
        expectSamePoints(*c, pts, 1e-6);
    }
    auto c7 = host::readScan(dir / "e.pts");
    EXPECT_EQ(c7->colour[5], pts[5].rgb);
    EXPECT_NEAR(c7->intensity[5], pts[5].intensity, 1e-6);
    EXPECT_TRUE(host::readScan(dir / "c.xyz")->intensity.empty());

    scanfiles::writeText(dir / "count.pts", "60\n" + pts7.substr(pts7.find('\n') + 1));
    EXPECT_NE(errorOf(dir / "count.pts").find("says 60"), std::string::npos);
    scanfiles::writeText(dir / "ragged.xyz", "1 2 3\n4 5 6 7\n");
    EXPECT_NE(errorOf(dir / "ragged.xyz").find("line 2"), std::string::npos);
    scanfiles::writeText(dir / "cols.xyz", "1 2\n");
    errorOf(dir / "cols.xyz");
    scanfiles::writeText(dir / "junk.txt", "1 2 3\n4 5 x\n");
    errorOf(dir / "junk.txt");
}

TEST(LasReader, EveryPointFormatWithScaleAndOffset) {
    auto dir = testsupport::scratchDir("reader-las");
    const glm::dvec3 offset(500000.0, 4200000.0, 100.0); // a UTM-like offset
    const auto pts = samplePoints(offset);
    for (unsigned f = 0; f <= 10; ++f) {
        const fs::path p = dir / ("f" + std::to_string(f) + ".las");
        scanfiles::writeBytes(p, scanfiles::las(pts, f, offset));
        host::ReadReport rep;
        auto c = host::readScan(p, &rep);
        ASSERT_TRUE(c.ok()) << "format " << f << ": " << c.error().message;
        expectSamePoints(*c, pts, 0.0006); // LAS stores millimetres here (scale 0.001): half a unit of rounding
        EXPECT_GT(glm::length(c->origin), 4e6) << "the large offset moved into the origin";
        const bool hasRgb = f == 2 || f == 3 || f == 5 || f == 7 || f == 8 || f == 10;
        EXPECT_EQ(c->colour.size(), hasRgb ? pts.size() : 0u) << f;
        if (hasRgb) {
            EXPECT_EQ(c->colour[4], pts[4].rgb);
        }
    }
}

TEST(LasReader, BadInputAndCompressedLas) {
    auto dir = testsupport::scratchDir("reader-las-bad");
    const auto pts = samplePoints();
    auto good = scanfiles::las(pts, 3, {0, 0, 0});
    std::vector<uint8_t> cut(good.begin(), good.end() - 10);
    scanfiles::writeBytes(dir / "cut.las", cut);
    EXPECT_NE(errorOf(dir / "cut.las").find("truncated"), std::string::npos);
    scanfiles::writeBytes(dir / "count.las", scanfiles::las(pts, 1, {0, 0, 0}, 1000));
    errorOf(dir / "count.las");
    auto laz = good;
    laz[104] |= 0x80; // how LASzip marks compressed point data
    scanfiles::writeBytes(dir / "marked.las", laz);
    EXPECT_NE(errorOf(dir / "marked.las").find("compressed LAS is not supported, decompress it first"),
              std::string::npos);
    scanfiles::writeBytes(dir / "scan.laz", good);
    EXPECT_NE(errorOf(dir / "scan.laz").find("compressed LAS is not supported, decompress it first"),
              std::string::npos);
    scanfiles::writeText(dir / "short.las", "LASF");
    errorOf(dir / "short.las");
    auto sig = good;
    sig[0] = 'X';
    scanfiles::writeBytes(dir / "sig.las", sig);
    errorOf(dir / "sig.las");
}

TEST(ScanReader, UnknownExtensionAndMissingFile) {
    auto dir = testsupport::scratchDir("reader-ext");
    scanfiles::writeText(dir / "scan.rcp", "x");
    EXPECT_NE(errorOf(dir / "scan.rcp").find("unknown scan format"), std::string::npos);
    scanfiles::writeText(dir / "scan.e57", "x");
    EXPECT_NE(errorOf(dir / "scan.e57").find("not an E57 file"), std::string::npos);
    EXPECT_FALSE(host::readScan(dir / "absent.ply").ok());
}

TEST(ScanReader, NonFinitePointsAreDroppedAndCountedByReason) {
    auto dir = testsupport::scratchDir("reader-nan");
    scanfiles::writeText(dir / "n.xyz", "1 2 3\nnan 0 0\n0 inf 0\n0 0 -inf\n4 5 6\n0 0 1e999\n");
    host::ReadReport rep;
    auto c = host::readScan(dir / "n.xyz", &rep);
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->size(), 2u);
    EXPECT_EQ(rep.pointsRead, 6u);
    EXPECT_EQ(rep.dropped["nan"], 1u);
    EXPECT_EQ(rep.dropped["inf"], 3u);
    for (const auto& p : c->positions) EXPECT_TRUE(std::isfinite(p.x + p.y + p.z));
}

TEST(ScanReader, EmptyAndSinglePointClouds) {
    auto dir = testsupport::scratchDir("reader-tiny");
    scanfiles::writeText(dir / "empty.xyz", "");
    auto e = host::readScan(dir / "empty.xyz");
    ASSERT_TRUE(e.ok()) << "an empty cloud reads as empty; the pipeline rejects it with its own message";
    EXPECT_TRUE(e->empty());
    scanfiles::writeText(dir / "one.xyz", "1000000.25 -2000000.5 12.125\n");
    auto one = host::readScan(dir / "one.xyz");
    ASSERT_TRUE(one.ok());
    ASSERT_EQ(one->size(), 1u);
    EXPECT_EQ(world(*one, 0), glm::dvec3(1000000.25, -2000000.5, 12.125));
}

TEST(ScanReader, MillionMetreOffsetsKeepSubMillimetrePrecision) {
    auto dir = testsupport::scratchDir("reader-offset");
    const glm::dvec3 big(1e6, 2e6, 1e6);
    const auto near0 = samplePoints();
    const auto far = samplePoints(big);
    scanfiles::writeBytes(dir / "near.ply", scanfiles::ply(near0, "binary_little_endian", true));
    scanfiles::writeBytes(dir / "far.ply", scanfiles::ply(far, "binary_little_endian", true));
    auto a = host::readScan(dir / "near.ply");
    auto b = host::readScan(dir / "far.ply");
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(b->origin - a->origin, big) << "the offset goes into the double origin, whole metres";
    // A float holding 1e6 would be off by up to 3 cm; local floats keep the points to float precision of ~5 m.
    expectSamePoints(*b, far, 1e-6);
    for (size_t i = 0; i < a->size(); ++i) EXPECT_EQ(a->positions[i], b->positions[i]);
}

TEST(ScanReader, MergesScansWithTransformsAndScannerOrigins) {
    auto dir = testsupport::scratchDir("reader-merge");
    const auto pts = samplePoints();
    scanfiles::writeBytes(dir / "a.pcd", scanfiles::pcd(pts, "binary", {0, 0, 0}));
    scanfiles::writeBytes(dir / "b.ply", scanfiles::ply(pts, "ascii", false));
    // A quarter turn about z and a shift of (10, 0, 0).
    scanfiles::writeText(dir / "t.txt", "# b into a\n0 -1 0 10\n1 0 0 0\n0 0 1 0\n0 0 0 1\n");
    auto t = host::readTransformFile(dir / "t.txt");
    ASSERT_TRUE(t.ok()) << t.error().message;
    host::Context ctx;
    host::ReadReport rep;
    auto c = host::readScans(ctx, {}, {{dir / "a.pcd", {}, {}}, {dir / "b.ply", *t, glm::dvec3(1, 0, 0)}}, &rep);
    ASSERT_TRUE(c.ok()) << c.error().message;
    ASSERT_EQ(c->size(), 2 * pts.size());
    EXPECT_EQ(rep.pointsKept, 2 * pts.size());
    ASSERT_EQ(c->scannerOrigins.size(), 2u);
    EXPECT_NEAR(glm::distance(c->scannerOrigins[1], glm::dvec3(10, 1, 0)), 0, 1e-12) << "the origin is transformed too";
    EXPECT_EQ(c->station[0], 0);
    EXPECT_EQ(c->station[pts.size()], 1);
    const glm::dvec3 q = pts[5].p, w = world(*c, pts.size() + 5);
    EXPECT_NEAR(w.x, 10 - q.y, 1e-5);
    EXPECT_NEAR(w.y, q.x, 1e-5);
    EXPECT_TRUE(c->colour.empty()) << "an attribute only some scans have is dropped, not made up";

    scanfiles::writeText(dir / "bad.txt", "1 0 0\n0 1 0\n");
    EXPECT_FALSE(host::readTransformFile(dir / "bad.txt").ok());
    scanfiles::writeText(dir / "proj.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n");
    EXPECT_FALSE(host::readTransformFile(dir / "proj.txt").ok());
}

// The streamed read hands on the same records as the whole read, in chunks of the size asked for (PLY in every
// encoding, XYZ, PTS and LAS); an error of the callback stops the read and comes back.
TEST(ScanReader, StreamedInChunksGivesTheWholeRead) {
    auto dir = testsupport::scratchDir("reader-stream");
    const auto pts = samplePoints({500000.25, 4000000.5, 12.0});
    std::vector<fs::path> files;
    for (std::string format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        files.push_back(dir / (format + ".ply"));
        scanfiles::writeBytes(files.back(), scanfiles::ply(pts, format, true));
    }
    std::string xyz;
    for (const auto& q : pts)
        xyz += scanfiles::fmt(q.p.x) + " " + scanfiles::fmt(q.p.y) + " " + scanfiles::fmt(q.p.z) + "\n";
    files.push_back(dir / "a.xyz");
    scanfiles::writeText(files.back(), xyz);
    files.push_back(dir / "b.pts");
    scanfiles::writeText(files.back(), std::to_string(pts.size()) + "\n" + xyz);
    const std::pair<unsigned, const char*> lasFiles[] = {{1, "f1.las"}, {3, "f3.las"}, {7, "f7.las"}};
    for (const auto& [format, name] : lasFiles) { // without colour, with colour, LAS 1.4's
        files.push_back(dir / name);
        scanfiles::writeBytes(files.back(), scanfiles::las(pts, format, {500000, 4000000, 0}));
    }
    for (const auto& f : files)
        for (const size_t chunk : {size_t(1), size_t(7), size_t(50), size_t(1000)}) {
            auto whole = host::readScanRaw(f);
            ASSERT_TRUE(whole.ok()) << f << ": " << whole.error().message;
            host::RawScan head, all;
            size_t chunks = 0;
            auto st = host::streamScanRaw(f, chunk, head, [&](host::RawScan& c) {
                EXPECT_LE(c.xyz.size(), chunk);
                EXPECT_TRUE(c.intensity.empty() || c.intensity.size() == c.xyz.size());
                ++chunks;
                host::appendChunk(all, c);
                return host::Status(host::Ok{});
            });
            ASSERT_TRUE(st.ok()) << f << ": " << st.error().message;
            EXPECT_EQ(chunks, (pts.size() + chunk - 1) / chunk) << f << " in chunks of " << chunk;
            EXPECT_EQ(all.xyz, whole->xyz) << f;
            EXPECT_EQ(all.intensity, whole->intensity) << f;
            EXPECT_EQ(all.colour, whole->colour) << f;
            EXPECT_EQ(head.source, whole->source);
            // Stopped by the callback after the second chunk.
            host::RawScan head2;
            size_t seen = 0;
            st = host::streamScanRaw(f, 7, head2, [&](host::RawScan&) {
                return ++seen == 2 ? host::Status(host::Error::runtime("enough")) : host::Status(host::Ok{});
            });
            ASSERT_FALSE(st.ok());
            EXPECT_EQ(st.error().message, "enough");
            EXPECT_EQ(seen, 2u);
        }
}
