#!/usr/bin/python3
"""bench_model_open3d: the baseline of bench_model's "model steps" with Open3D 0.16 (Debian python3-open3d).

    /usr/bin/python3 tools/bench_model_open3d.py CLOUD.ply [--reps R]

CLOUD.ply is what `bench_model --write-cloud` writes (binary little-endian x y z and ushort scalar_station, header
comments `comment bench voxel H` and `comment scanner_origin I X Y Z`). Steps, each timed, median of R after one warm-up
run, the walkscan pipeline's steps done Open3D's way:
  downsample  PointCloud.voxel_down_sample(H) (one centroid per occupied voxel), the voxel's station from
              voxel_down_sample_and_trace's point indices (like walkscan's down-sampling, which keeps one);
  normals     estimate_normals(KDTreeSearchParamRadius(3 H)) (the walkscan default radius), flipped toward the
              voxel's station;
  classify    n_z > cos 20 deg;
  surfaces    cluster_dbscan(eps = 2 H, min_points = 1) of the walk points (walkscan's adjacency reach), clusters
              below 0.1 m^2 (0.1 / H^2 points) dropped.
"""
import statistics
import sys
import time

import numpy as np
import open3d as o3d

PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
             "float": "f4", "double": "f8", "int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2",
             "int32": "i4", "uint32": "u4", "float32": "f4", "float64": "f8"}


def read_cloud(path):
    voxel, stations, fields, count, in_vertex = None, [], [], 0, False
    with open(path, "rb") as f:
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"bench_model_open3d: {path}: no end_header")
            words = line.decode("ascii", "replace").split()
            if not words:
                continue
            if words[0] == "format" and words[1] != "binary_little_endian":
                sys.exit(f"bench_model_open3d: {path}: only binary_little_endian PLY is read")
            if words[:3] == ["comment", "bench", "voxel"]:
                voxel = float(words[3])
            elif words[:2] == ["comment", "scanner_origin"]:  # host::writePly: comment scanner_origin I X Y Z
                stations.append([float(w) for w in words[3:6]])
            elif words[0] == "element":
                in_vertex = words[1] == "vertex"
                if in_vertex:
                    count = int(words[2])
            elif words[0] == "property" and in_vertex:
                fields.append((words[2], "<" + PLY_TYPES[words[1]]))
            elif words[0] == "end_header":
                break
        data = np.fromfile(f, dtype=np.dtype(fields), count=count)
    if len(data) != count:
        sys.exit(f"bench_model_open3d: {path}: truncated")
    if voxel is None:
        sys.exit(f"bench_model_open3d: {path}: no 'comment bench voxel H' line")
    xyz = np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float64)
    station = data["scalar_station"].astype(np.int64) if "scalar_station" in data.dtype.names else None
    return xyz, station, np.array(stations, dtype=np.float64).reshape(-1, 3), voxel


def run_once(pcd, station, stations, h):
    t = {}
    cos_max = np.cos(np.radians(20.0))
    t0 = time.perf_counter()
    lo, hi = pcd.get_min_bound(), pcd.get_max_bound()
    down, cubic_id, _ = pcd.voxel_down_sample_and_trace(h, lo, hi, False)
    if station is not None and len(stations):
        vstation = station[np.asarray(cubic_id).max(axis=1)]  # one of the voxel's points (-1 marks unused slots)
    else:
        vstation = None
    t["downsample"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    down.estimate_normals(o3d.geometry.KDTreeSearchParamRadius(3 * h))
    n = np.asarray(down.normals)
    if vstation is not None:
        to_scanner = stations[vstation] - np.asarray(down.points)
        flip = np.einsum("ij,ij->i", n, to_scanner) < 0
        n[flip] *= -1
        down.normals = o3d.utility.Vector3dVector(n)
    t["normals"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    walk = down.select_by_index(np.flatnonzero(n[:, 2] > cos_max))
    t["classify"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    labels = np.asarray(walk.cluster_dbscan(eps=2 * h, min_points=1, print_progress=False))
    sizes = np.bincount(labels[labels >= 0]) if len(labels) else np.zeros(0, dtype=np.int64)
    surfaces = int(np.count_nonzero(sizes >= np.ceil(0.1 / (h * h))))
    t["surfaces"] = time.perf_counter() - t0
    return t, len(down.points), len(walk.points), surfaces


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    reps = int(args[args.index("--reps") + 1]) if "--reps" in args else 3
    xyz, station, stations, h = read_cloud(args[0])
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    times = {}
    for rep in range(reps + 1):
        t, voxels, walk, surfaces = run_once(pcd, station, stations, h)
        if rep == 0:
            continue  # warm-up
        for k, v in t.items():
            times.setdefault(k, []).append(v)
    print(f"open3d {o3d.__version__}: {len(xyz)} points, voxel {h:.4f} m: voxels {voxels}, walk points {walk}, "
          f"walk surfaces {surfaces}")
    steps = 0.0
    for k in ("downsample", "normals", "classify", "surfaces"):
        med = statistics.median(times[k])
        steps += med
        print(f"  {k:<12} {med:10.3f}")
    print(f"  {'model steps':<12} {steps:10.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
