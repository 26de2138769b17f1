// bench_model_pcl: the baseline of bench_model's "model steps" with PCL 1.13 on the same cloud file:
//   build/bin/bench_model_pcl CLOUD.ply [--reps R]
// CLOUD.ply is what `bench_model --write-cloud` writes: binary little-endian vertices (x y z, float or double, and
// ushort scalar_station), with header comments `comment bench voxel H` and `comment scanner_origin I X Y Z`.
// Steps, each timed, median of R after one warm-up run (the same steps as the walkscan pipeline, PCL's way):
//   downsample  pcl::VoxelGrid with leaf H (one centroid per occupied voxel);
//   normals     pcl::NormalEstimationOMP, radius 3 H (the walkscan default), k-d tree search, flipped toward the
//               station of the voxel's first point;
//   classify    n·z > cos 20°;
//   surfaces    pcl::EuclideanClusterExtraction of the walk points, tolerance 2 H (walkscan's adjacency reach),
//               clusters below 0.1 m² (0.1 / H² points) dropped.
// Built only when CMake finds PCL, and only on request (not part of `all`): tools/bench_model_compare builds it.
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Cloud {
    pcl::PointCloud<pcl::PointXYZ>::Ptr points{new pcl::PointCloud<pcl::PointXYZ>};
    std::vector<unsigned short> station;
    std::vector<Eigen::Vector3f> stations;
    double voxel = 0;
};

// Reads the vertex element of a binary little-endian PLY (the layout bench_model writes). Empty message = ok.
std::string readCloud(const std::string& path, Cloud& out) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return path + ": cannot open";
    std::string line;
    size_t count = 0, stride = 0;
    struct Prop {
        std::string name, type;
        size_t offset;
    };
    std::vector<Prop> props;
    bool inVertex = false;
    const std::map<std::string, size_t> sizes{{"char", 1},  {"uchar", 1},  {"short", 2},   {"ushort", 2},
                                              {"int", 4},   {"uint", 4},   {"float", 4},   {"double", 8},
                                              {"int8", 1},  {"uint8", 1},  {"int16", 2},   {"uint16", 2},
                                              {"int32", 4}, {"uint32", 4}, {"float32", 4}, {"float64", 8}};
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream ls(line);
        std::string w;
        ls >> w;
        if (w == "format" && line.find("binary_little_endian") == std::string::npos)
            return path + ": only binary_little_endian PLY is read";
        if (w == "comment") {
            std::string tag, key;
            ls >> tag >> key;
            if (tag == "bench" && key == "voxel") ls >> out.voxel;
            if (tag == "scanner_origin") { // host::writePly: comment scanner_origin INDEX X Y Z
                double x, y, z;
                ls >> x >> y >> z;
                out.stations.emplace_back(float(x), float(y), float(z));
            }
        } else if (w == "element") {
            std::string name;
            ls >> name;
            inVertex = name == "vertex";
            if (inVertex) ls >> count;
        } else if (w == "property" && inVertex) {
            std::string type, name;
            ls >> type >> name;
            auto s = sizes.find(type);
            if (s == sizes.end()) return path + ": property type '" + type + "' not read";
            props.push_back({name, type, stride});
            stride += s->second;
        } else if (w == "end_header") {
            break;
        }
    }
    auto find = [&](const char* n) -> const Prop* {
        for (const auto& p : props)
            if (p.name == n) return &p;
        return nullptr;
    };
    const Prop *px = find("x"), *py = find("y"), *pz = find("z"), *ps = find("scalar_station");
    if (!px || !py || !pz || px->type != py->type || px->type != pz->type) return path + ": no x y z";
    if (!(out.voxel > 0)) return path + ": no 'comment bench voxel H' line";
    std::vector<char> data(count * stride);
    if (!in.read(data.data(), std::streamsize(data.size()))) return path + ": truncated";
    out.points->resize(count);
    out.station.assign(count, 0);
    const bool dbl = px->type == "double" || px->type == "float64";
    for (size_t i = 0; i < count; ++i) {
        const char* r = data.data() + i * stride;
        auto get = [&](const Prop* p) {
            if (dbl) {
                double d;
                std::memcpy(&d, r + p->offset, 8);
                return float(d);
            }
            float f;
            std::memcpy(&f, r + p->offset, 4);
            return f;
        };
        (*out.points)[i] = pcl::PointXYZ(get(px), get(py), get(pz));
        if (ps) std::memcpy(&out.station[i], r + ps->offset, 2);
    }
    return {};
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
        std::printf("usage: bench_model_pcl CLOUD.ply [--reps R]\n");
        return argc < 2 ? 2 : 0;
    }
    int reps = 3;
    for (int i = 2; i + 1 < argc; ++i)
        if (std::string(argv[i]) == "--reps") reps = std::max(1, std::atoi(argv[i + 1]));
    Cloud cloud;
    if (auto err = readCloud(argv[1], cloud); !err.empty()) {
        std::fprintf(stderr, "bench_model_pcl: %s\n", err.c_str());
        return 2;
    }
    const float h = float(cloud.voxel);
    const float cosMax = float(std::cos(20.0 * M_PI / 180.0));
    std::map<std::string, std::vector<double>> times;
    size_t voxels = 0, walk = 0, surfaces = 0;
    for (int rep = 0; rep <= reps; ++rep) {
        std::map<std::string, double> t;
        // 1. Down-sampling and a station per voxel from the leaf layout.
        double t0 = now();
        pcl::PointCloud<pcl::PointXYZ>::Ptr down(new pcl::PointCloud<pcl::PointXYZ>);
        pcl::VoxelGrid<pcl::PointXYZ> grid;
        grid.setInputCloud(cloud.points);
        grid.setLeafSize(h, h, h);
        grid.setSaveLeafLayout(true);
        grid.filter(*down);
        std::vector<int> voxelStation(down->size(), 0); // walkscan's down-sampling keeps a station per voxel too
        if (!cloud.stations.empty())
            for (size_t i = 0; i < cloud.points->size(); ++i) {
                const int c = grid.getCentroidIndex((*cloud.points)[i]);
                if (c >= 0) voxelStation[size_t(c)] = cloud.station[i];
            }
        t["downsample"] = now() - t0;
        // 2. Normals, oriented toward the station of one of the voxel's points.
        t0 = now();
        pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne;
        pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
        pcl::PointCloud<pcl::Normal> normals;
        ne.setInputCloud(down);
        ne.setSearchMethod(tree);
        ne.setRadiusSearch(3 * h);
        ne.compute(normals);
        for (size_t i = 0; i < down->size(); ++i) {
            auto& n = normals[i];
            if (!std::isfinite(n.normal_z) || cloud.stations.empty()) continue;
            const Eigen::Vector3f s = cloud.stations[size_t(voxelStation[i]) % cloud.stations.size()];
            pcl::flipNormalTowardsViewpoint((*down)[i], s.x(), s.y(), s.z(), n.normal_x, n.normal_y, n.normal_z);
        }
        t["normals"] = now() - t0;
        // 3. Classification.
        t0 = now();
        pcl::PointCloud<pcl::PointXYZ>::Ptr walkPts(new pcl::PointCloud<pcl::PointXYZ>);
        for (size_t i = 0; i < down->size(); ++i)
            if (std::isfinite(normals[i].normal_z) && normals[i].normal_z > cosMax) walkPts->push_back((*down)[i]);
        t["classify"] = now() - t0;
        // 4. Region growing.
        t0 = now();
        pcl::search::KdTree<pcl::PointXYZ>::Ptr walkTree(new pcl::search::KdTree<pcl::PointXYZ>);
        walkTree->setInputCloud(walkPts);
        pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
        ec.setClusterTolerance(2 * h);
        ec.setMinClusterSize(int(std::ceil(0.1 / (double(h) * h))));
        ec.setMaxClusterSize(int(walkPts->size()) + 1);
        ec.setSearchMethod(walkTree);
        ec.setInputCloud(walkPts);
        std::vector<pcl::PointIndices> clusters;
        ec.extract(clusters);
        t["surfaces"] = now() - t0;
        voxels = down->size();
        walk = walkPts->size();
        surfaces = clusters.size();
        if (rep == 0) continue; // warm-up
        for (auto& [k, v] : t) times[k].push_back(v);
    }
    std::printf("pcl %d.%d: %zu points, voxel %.4f m: voxels %zu, walk points %zu, walk surfaces %zu\n",
                PCL_MAJOR_VERSION, PCL_MINOR_VERSION, cloud.points->size(), double(h), voxels, walk, surfaces);
    double steps = 0;
    for (const char* s : {"downsample", "normals", "classify", "surfaces"}) {
        auto v = times[s];
        std::sort(v.begin(), v.end());
        const double med = v[v.size() / 2];
        steps += med;
        std::printf("  %-12s %10.3f\n", s, med);
    }
    std::printf("  %-12s %10.3f\n", "model steps", steps);
    return 0;
}
