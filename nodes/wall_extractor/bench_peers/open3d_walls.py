"""Open3D side of the wall benchmark: planar patches (Open3D's detect_planar_patches, the
robust planar-patch detector of Araujo & Oliveira 2020) on the same cloud, after the same
3 cm voxel level of detail and k=16 normals as bench_walls. One JSON line per stage, with wall
time and process CPU time (user + system of all threads).
usage: open3d_walls.py room.ply [leaf_m (0 = full cloud)]"""
import json, resource, sys, time

import numpy as np
import open3d as o3d

path = sys.argv[1]
leaf = float(sys.argv[2]) if len(sys.argv) > 2 else 0.03
variant = f"voxel_{round(leaf * 1000)}mm" if leaf > 0 else "full_cloud"
n_in = 0


def stage(name, f):
    t, c = time.perf_counter(), time.process_time()
    out = f()
    s, c = time.perf_counter() - t, time.process_time() - c
    # ru_maxrss is the process peak so far (kB); Python cannot reset it per stage.
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"tool": "open3d", "variant": variant, "n": n_in, "stage": name,
                      "seconds": round(s, 3), "cpu_seconds": round(c, 3), "peak_rss_mb_so_far": round(peak), "out": out}), flush=True)


pcd = None


def read():
    global pcd, n_in
    pcd = o3d.io.read_point_cloud(path)
    n_in = len(pcd.points)
    return f"{n_in} points"


stage("read_ply", read)
if leaf > 0:
    def vox():
        global pcd
        pcd = pcd.voxel_down_sample(leaf)
        return f"{len(pcd.points)} LoD points"
    stage("voxel_lod", vox)
stage("knn_normals", lambda: (pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16)), "k=16")[1])


def patches():
    p = pcd.detect_planar_patches(normal_variance_threshold_deg=60, coplanarity_deg=75,
                                  outlier_ratio=0.75, min_plane_edge_length=0.45,
                                  min_num_points=150,
                                  search_param=o3d.geometry.KDTreeSearchParamKNN(knn=16))
    vertical = sum(1 for b in p if abs(np.asarray(b.R)[:, 2][2]) < 0.17)
    return f"{len(p)} patches, {vertical} vertical"


stage("planar_patches", patches)
