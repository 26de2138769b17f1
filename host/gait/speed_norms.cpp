// The speed model from the Schwartz 2008 normative curves (speed_norms.h).
#include "gait/speed_norms.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace host {

namespace {

struct NormFile {
    const char* name;
    double sign; // the file's convention to the DHM's
};
// In NormJoint order. The files give adduction positive; the DHM abduction.
constexpr NormFile FILES[NORM_JOINTS] = {{"AHip_FlexExt.txt", 1.0},
                                         {"AHip_AddAbd.txt", -1.0},
                                         {"AHip_IntExt.txt", 1.0},
                                         {"AKnee_FlexExt.txt", 1.0},
                                         {"AAnkle_DfPf.txt", 1.0}};

// Least-squares slope of y against the groups' speeds.
template <class Y> double groupSlope(const Y& y) {
    double mx = 0, my = 0;
    for (size_t g = 0; g < 5; ++g) mx += SCHWARTZ_GROUP_SPEED[g], my += y[g];
    mx /= 5, my /= 5;
    double sxy = 0, sxx = 0;
    for (size_t g = 0; g < 5; ++g) {
        const double dx = SCHWARTZ_GROUP_SPEED[g] - mx;
        sxy += dx * (y[g] - my), sxx += dx * dx;
    }
    return sxy / sxx;
}

// A group's curve (51 samples over the cycle) at the free group's timing: the cycle's events (contact, opposite
// foot-off, opposite contact, own foot-off, contact) of the free group mapped piecewise linearly onto the group's.
std::array<double, NORM_SAMPLES> registered(const std::array<double, NORM_SAMPLES>& y, size_t g) {
    const double free[5] = {0, SCHWARTZ_GROUP_OPPOSITE_FOOT_OFF[2], 50, SCHWARTZ_GROUP_FOOT_OFF[2], 100};
    const double own[5] = {0, SCHWARTZ_GROUP_OPPOSITE_FOOT_OFF[g], 50, SCHWARTZ_GROUP_FOOT_OFF[g], 100};
    std::array<double, NORM_SAMPLES> out{};
    for (int k = 0; k < NORM_SAMPLES; ++k) {
        const double x = 2.0 * k;
        int i = 0;
        while (i < 3 && x > free[i + 1] + 1e-12) ++i;
        const double t = own[i] + (x - free[i]) * (own[i + 1] - own[i]) / (free[i + 1] - free[i]);
        const double u = t / 2.0;
        const int j = std::min(NORM_SAMPLES - 2, int(u));
        out[size_t(k)] = y[size_t(j)] + (u - j) * (y[size_t(j + 1)] - y[size_t(j)]);
    }
    return out;
}

} // namespace

double SpeedNorms::slopeAt(NormJoint j, double cyclePhase) const {
    const double x = (cyclePhase - std::floor(cyclePhase)) * (NORM_SAMPLES - 1);
    const int i = std::min(NORM_SAMPLES - 2, int(x));
    const double u = x - double(i);
    const auto& s = slopeDeg[size_t(j)];
    return s[size_t(i)] + u * (s[size_t(i + 1)] - s[size_t(i)]);
}

double dimensionlessSpeed(double speed, double legLength) {
    return speed / std::sqrt(9.81 * legLength);
}

Result<SpeedNorms> fitSpeedNorms(const std::filesystem::path& dir) {
    SpeedNorms n;
    for (int j = 0; j < NORM_JOINTS; ++j) {
        const std::filesystem::path path = dir / FILES[j].name;
        std::ifstream in(path);
        if (!in) return Error::badInput(path.string() + ": cannot be read (a Schwartz 2008 norm file)");
        std::array<std::array<double, NORM_SAMPLES>, 5> groups{};
        std::string line;
        int row = 0, lineNo = 0;
        while (std::getline(in, line)) {
            ++lineNo;
            if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
            std::istringstream ss(line);
            std::vector<double> v;
            double x;
            while (ss >> x) v.push_back(x);
            if (v.size() != 16 || !ss.eof())
                return Error::badInput(path.string() + ":" + std::to_string(lineNo) +
                                       ": expected 16 numbers (% of cycle, then mean - SD, mean, mean + SD of five "
                                       "speed groups)");
            if (row >= NORM_SAMPLES || std::abs(v[0] - 2.0 * row) > 1e-6)
                return Error::badInput(path.string() + ":" + std::to_string(lineNo) + ": expected " +
                                       std::to_string(2 * row) + " % of the cycle in the first column, 51 rows");
            for (size_t g = 0; g < 5; ++g) groups[g][size_t(row)] = FILES[j].sign * v[2 + 3 * g];
            ++row;
        }
        if (row != NORM_SAMPLES)
            return Error::badInput(path.string() + ": " + std::to_string(row) + " rows, expected 51 (0 to 100 %)");
        for (size_t g = 0; g < 5; ++g) groups[g] = registered(groups[g], g);
        for (int k = 0; k < NORM_SAMPLES; ++k) {
            std::array<double, 5> means{};
            for (size_t g = 0; g < 5; ++g) means[g] = groups[g][size_t(k)];
            n.slopeDeg[size_t(j)][size_t(k)] = groupSlope(means);
        }
    }
    std::array<double, 5> footOff{};
    for (size_t g = 0; g < 5; ++g) footOff[g] = 0.01 * SCHWARTZ_GROUP_FOOT_OFF[g];
    n.footOffSlope = groupSlope(footOff);
    return n;
}

const SpeedNorms& builtinSpeedNorms() {
    static const SpeedNorms norms = [] {
        SpeedNorms n;
        // fitSpeedNorms("../shared/data/norms/schwartz2008"), degrees per unit v* rounded to 0.001 (the data test
        // test_host_gait_data prints this table when it no longer matches the files).
        static constexpr double TABLE[NORM_JOINTS][NORM_SAMPLES] = {
#include "gait/speed_norms_table.inc"
        };
        for (int j = 0; j < NORM_JOINTS; ++j)
            for (int i = 0; i < NORM_SAMPLES; ++i) n.slopeDeg[size_t(j)][size_t(i)] = TABLE[j][i];
        std::array<double, 5> footOff{};
        for (size_t g = 0; g < 5; ++g) footOff[g] = 0.01 * SCHWARTZ_GROUP_FOOT_OFF[g];
        n.footOffSlope = groupSlope(footOff);
        return n;
    }();
    return norms;
}

} // namespace host
