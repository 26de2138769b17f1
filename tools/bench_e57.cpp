// Benchmark: E57 read throughput. Writes a synthetic multi-station scan (N points in S stations, each a ring room of
// points with intensity, posed by a yaw and a translation) with the E57 writer in three coordinate encodings:
// single-precision floats, scaled integers of 0.1 mm (bit-packed) and doubles; then times host::readScanRaw on each
// (pages, CRC-32C, XML, decoding, poses: the reader proper) and host::readScan (plus the shift to a local origin),
// best of R runs, and prints points per second with the machine it ran on.
// Run: build/bin/bench_e57 [--points N] [--stations S] [--repeat R] [--dir DIR]
#include "core/context.h"
#include "io/e57.h"
#include "io/scan_reader.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <time.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

std::string machine() {
    std::ifstream f("/proc/cpuinfo");
    std::string line, model = "unknown CPU";
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    double load[1] = {0};
    if (getloadavg(load, 1) < 1) load[0] = -1;
    char buf[512];
    std::snprintf(buf, sizeof buf, "%s, %u hardware threads, host %s, load average %.2f", model.c_str(),
                  std::thread::hardware_concurrency(), host, load[0]);
    return buf;
}

/// CPU seconds of this thread: on a shared machine other load stretches the wall clock but not this.
double cpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void die(const std::string& what) {
    std::fprintf(stderr, "bench_e57: %s\n", what.c_str());
    std::exit(1);
}

} // namespace

int main(int argc, char** argv) {
    size_t points = 10000000, stations = 4;
    int repeat = 3;
    fs::path dir = fs::temp_directory_path() / ("walkscan-bench-e57-" + std::to_string(getpid()));
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--points"))
            points = std::strtoull(argv[i + 1], nullptr, 10);
        else if (!std::strcmp(argv[i], "--stations"))
            stations = std::strtoull(argv[i + 1], nullptr, 10);
        else if (!std::strcmp(argv[i], "--repeat"))
            repeat = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--dir"))
            dir = argv[i + 1];
        else
            die(std::string("unknown option ") + argv[i] + " (--points N --stations S --repeat R --dir DIR)");
    }
    if (points == 0 || stations == 0 || repeat < 1) die("--points, --stations and --repeat must be positive");
    fs::create_directories(dir);
    std::printf("bench_e57: %zu points in %zu stations; machine: %s\n", points, stations, machine().c_str());

    // The scan: each station sees a 10 x 8 x 3 m room around it (walls, floor and ceiling as one distorted ring).
    std::vector<host::E57WriteScan> scans(stations);
    for (size_t s = 0; s < stations; ++s) {
        auto& sc = scans[s];
        sc.name = "station " + std::to_string(s);
        const double yaw = 0.7 * double(s);
        sc.pose.rotation = glm::dquat(std::cos(yaw / 2), 0, 0, std::sin(yaw / 2));
        sc.pose.translation = {500000.0 + 12.0 * double(s), 5000000.0, 101.6};
        const size_t n = points / stations + (s < points % stations ? 1 : 0);
        sc.xyz.resize(n);
        sc.intensity.resize(n);
        for (size_t i = 0; i < n; ++i) {
            const double a = 2 * M_PI * double(i) / double(n) * 977.0, e = std::sin(double(i) * 0.001) * 1.2;
            const double r = 4.0 + 1.0 * std::cos(3 * a);
            sc.xyz[i] = {r * std::cos(a) * std::cos(e), r * std::sin(a) * std::cos(e),
                         std::clamp(r * std::sin(e), -1.6, 1.4)};
            sc.intensity[i] = float(i % 1000) / 1000.0f;
        }
    }
    using Enc = host::E57WriteOptions::Encoding;
    const std::pair<const char*, host::E57WriteOptions> encodings[] = {
        {"float32", {Enc::Float32, 1e-4, false}},
        {"scaled integer 0.1 mm", {Enc::ScaledInteger, 1e-4, false}},
        {"float64", {Enc::Float64, 1e-4, false}}};
    std::printf("%-22s %8s %8s %15s %15s %15s\n", "encoding", "file MB", "write s", "readRaw Mpt/s", "readRaw cpu",
                "readScan Mpt/s");
    for (const auto& [name, opt] : encodings) {
        const fs::path path = dir / (std::string(name).substr(0, 7) + ".e57");
        const double t0 = host::nowSeconds();
        auto w = host::E57Writer::create(path, opt);
        if (!w) die(w.error().message);
        for (const auto& sc : scans)
            if (auto st = w->addScan(sc); !st) die(st.error().message);
        if (auto st = w->finish(); !st) die(st.error().message);
        const double writeSeconds = host::nowSeconds() - t0;
        double bestRaw = 1e30, bestScan = 1e30, bestCpu = 1e30;
        for (int r = 0; r < repeat; ++r) {
            double t = host::nowSeconds();
            const double c = cpuSeconds();
            auto raw = host::readScanRaw(path);
            if (!raw) die(raw.error().message);
            if (raw->xyz.size() != points) die("read " + std::to_string(raw->xyz.size()) + " points");
            bestRaw = std::min(bestRaw, host::nowSeconds() - t);
            bestCpu = std::min(bestCpu, cpuSeconds() - c);
            raw = host::Error::runtime("released");
            t = host::nowSeconds();
            auto cloud = host::readScan(path);
            if (!cloud) die(cloud.error().message);
            bestScan = std::min(bestScan, host::nowSeconds() - t);
        }
        std::printf("%-22s %8.1f %8.2f %15.1f %15.1f %15.1f\n", name, double(fs::file_size(path)) / 1e6, writeSeconds,
                    double(points) / bestRaw / 1e6, double(points) / bestCpu / 1e6, double(points) / bestScan / 1e6);
        fs::remove(path);
    }
    fs::remove_all(dir);
    std::printf("(one thread; best of %d runs; Mpt/s by the wall clock, and by the thread's CPU time, which other load "
                "on a shared machine does not stretch; the file is in the page cache after writing)\n",
                repeat);
    return 0;
}
