"""Open3D side of the cloud-stage comparison (same file and parameters as cloud_stages.rs)."""
import json
import resource
import sys
import time

import open3d as o3d


def peak_rss_mb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def stage(n, name, fn):
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    t = time.perf_counter()
    out = fn()
    s = time.perf_counter() - t
    print(json.dumps({"tool": "open3d", "n": n, "stage": name, "seconds": round(s, 3),
                      "peak_rss_mb": round(peak_rss_mb()), "out": out}), flush=True)


def main():
    pcd = o3d.io.read_point_cloud(sys.argv[1])
    n = len(pcd.points)
    stage(n, "voxel_2cm", lambda: f"{len(pcd.voxel_down_sample(0.02).points)} points")
    stage(n, "sor_k16", lambda: f"{n - len(pcd.remove_statistical_outlier(16, 1.0)[1])} removed")

    def normals():
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
        return f"{len(pcd.normals)} normals"

    stage(n, "normals_k16", normals)


if __name__ == "__main__":
    main()
