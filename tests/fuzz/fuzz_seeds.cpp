// fuzz_seeds OUTDIR: writes tiny seed inputs for the harnesses, one folder per harness (OUTDIR/ply, OUTDIR/pcd, ...),
// with walkscan's own writers (the PLY writer, the model and graph writers) and the reader tests' format writers
// (tests/host/io/scan_files.h, written from the format specifications). tools/ci_checks.sh adds seeds made from
// ../shared/data and from `walkscan scene` / `walkscan model`.
#include "io/e57.h"
#include "io/ply_writer.h"
#include "model/model_io.h"
#include "navgraph/graph_io.h"

#include "fuzz_models.h"
#include "fuzz_support.h"
#include "scan_files.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::vector<scanfiles::Pt> samplePoints(glm::dvec3 offset) {
    std::vector<scanfiles::Pt> pts;
    for (int i = 0; i < 6; ++i) {
        scanfiles::Pt q;
        q.p = offset + glm::dvec3(0.1 * i, 0.05 * (i % 3), 0.02 * i);
        q.intensity = 0.1f * float(i);
        q.rgb = {uint8_t(40 * i), uint8_t(200 - 30 * i), 7};
        pts.push_back(q);
    }
    return pts;
}

std::string readAll(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_seeds OUTDIR\n");
        return 2;
    }
    const fs::path out = argv[1];
    for (const char* d : {"ply", "pcd", "las", "xyz", "e57", "ptx", "model_folder"}) fs::create_directories(out / d);
    const auto pts = samplePoints({0, 0, 0});
    const auto far = samplePoints({500000.0, 5000000.0, 100.0});

    for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"})
        for (bool dbl : {false, true})
            scanfiles::writeBytes(out / "ply" / (std::string(format) + (dbl ? "_double" : "_float") + ".ply"),
                                  scanfiles::ply(dbl ? far : pts, format, dbl));
    host::PointCloud cloud;
    for (const auto& q : pts) {
        cloud.positions.push_back(glm::vec3(q.p));
        cloud.normals.push_back({0.f, 0.f, 1.f});
        cloud.intensity.push_back(q.intensity);
        cloud.colour.push_back(q.rgb);
        cloud.label.push_back(1);
        cloud.labelId.push_back(3);
        cloud.station.push_back(0);
    }
    cloud.scannerOrigins.push_back({1, 2, 1.5});
    cloud.origin = {1000, 2000, 0};
    if (auto s = host::writePly(out / "ply" / "walkscan_writer.ply", cloud); !s) {
        std::fprintf(stderr, "fuzz_seeds: %s\n", s.error().message.c_str());
        return 1;
    }

    for (const char* data : {"ascii", "binary", "binary_compressed"})
        scanfiles::writeBytes(out / "pcd" / (std::string(data) + ".pcd"), scanfiles::pcd(pts, data, {1, 2, 3}));

    for (unsigned format = 0; format <= 10; ++format)
        scanfiles::writeBytes(out / "las" / ("format" + std::to_string(format) + ".las"),
                              scanfiles::las(far, format, {500000.0, 5000000.0, 0.0}));

    std::string xyz, xyzi, pts_;
    pts_ = std::to_string(pts.size()) + "\n";
    for (const auto& q : pts) {
        const std::string p = scanfiles::fmt(q.p.x) + " " + scanfiles::fmt(q.p.y) + " " + scanfiles::fmt(q.p.z);
        xyz += p + "\n";
        xyzi += p + " " + scanfiles::fmt(q.intensity) + " " + std::to_string(q.rgb.r) + " " + std::to_string(q.rgb.g) +
                " " + std::to_string(q.rgb.b) + "\n";
        pts_ +=
            p + " 12 " + std::to_string(q.rgb.r) + " " + std::to_string(q.rgb.g) + " " + std::to_string(q.rgb.b) + "\n";
    }
    scanfiles::writeText(out / "xyz" / "xyz.xyz", xyz);
    scanfiles::writeText(out / "xyz" / "xyz_intensity_rgb.xyz", "# x y z i r g b\n" + xyzi);
    scanfiles::writeText(out / "xyz" / "pts.pts", pts_);

    // E57: walkscan's writer in every encoding, two posed scans with intensity and colour.
    using Enc = host::E57WriteOptions::Encoding;
    const std::pair<const char*, host::E57WriteOptions> e57s[] = {{"float32", {Enc::Float32, 1e-4, false}},
                                                                  {"float64", {Enc::Float64, 1e-4, false}},
                                                                  {"scaled", {Enc::ScaledInteger, 1e-3, false}},
                                                                  {"spherical", {Enc::Float32, 1e-4, true}}};
    for (const auto& [name, opt] : e57s) {
        auto w = host::E57Writer::create(out / "e57" / (std::string(name) + ".e57"), opt);
        if (!w) {
            std::fprintf(stderr, "fuzz_seeds: %s\n", w.error().message.c_str());
            return 1;
        }
        for (int s = 0; s < 2; ++s) {
            host::E57WriteScan scan;
            scan.name = "station " + std::to_string(s);
            scan.pose.rotation = glm::dquat(0.8, 0.0, 0.0, 0.6);
            scan.pose.translation = {1.0 + s, 2.0, 1.5};
            for (const auto& q : (s ? far : pts)) {
                scan.xyz.push_back(q.p - (s ? glm::dvec3(500000.0, 5000000.0, 100.0) : glm::dvec3(0.0)));
                scan.intensity.push_back(q.intensity);
                scan.colour.push_back(q.rgb);
            }
            if (auto st = w->addScan(scan); !st) {
                std::fprintf(stderr, "fuzz_seeds: %s\n", st.error().message.c_str());
                return 1;
            }
        }
        if (auto st = w->finish(); !st) {
            std::fprintf(stderr, "fuzz_seeds: %s\n", st.error().message.c_str());
            return 1;
        }
    }
    // PTX: two scans, one with colour and a 0 0 0 point, one rotated and translated.
    std::string ptx = "2\n3\n1 2 1.5\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n1 2 1.5 1\n";
    for (size_t i = 0; i < 6; ++i) {
        const auto& q = pts[i];
        ptx += (i == 3 ? std::string("0 0 0")
                       : scanfiles::fmt(q.p.x) + " " + scanfiles::fmt(q.p.y) + " " + scanfiles::fmt(q.p.z)) +
               " " + scanfiles::fmt(double(q.intensity)) + " " + std::to_string(q.rgb.r) + " " +
               std::to_string(q.rgb.g) + " " + std::to_string(q.rgb.b) + "\n";
    }
    ptx += "1\n2\n-5 0 0\n0 1 0\n-1 0 0\n0 0 1\n0 1 0 0\n-1 0 0 0\n0 0 1 0\n-5 0 0 1\n2 0 0 0.75\n1 1 1 0.5\n";
    scanfiles::writeText(out / "ptx" / "two_scans.ptx", ptx);

    // The model folder of the harness's own tiny model, with an empty graph: one input that loads whole.
    const fs::path model = out / "model_folder" / "tiny.d";
    if (auto s = host::saveModel(fuzzsupport::tinyModel(), model); !s) {
        std::fprintf(stderr, "fuzz_seeds: %s\n", s.error().message.c_str());
        return 1;
    }
    if (auto s = host::saveNavGraph(host::NavGraph{}, model); !s) {
        std::fprintf(stderr, "fuzz_seeds: %s\n", s.error().message.c_str());
        return 1;
    }
    const std::string sep(fuzzsupport::FILE_SEPARATOR);
    std::ofstream(out / "model_folder" / "tiny", std::ios::binary)
        << readAll(model / "model.json") << sep << readAll(model / "points.ply") << sep
        << readAll(model / host::GRAPH_BIN_FILE);
    fs::remove_all(model);
    std::printf("fuzz_seeds: seeds written to %s\n", out.c_str());
    return 0;
}
