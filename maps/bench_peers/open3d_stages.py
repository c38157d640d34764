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
    c = time.process_time()
    out = fn()
    s = time.perf_counter() - t
    c = time.process_time() - c
    print(json.dumps({"tool": "open3d", "n": n, "stage": name, "seconds": round(s, 3),
                      "cpu_s": round(c, 3),
                      "peak_rss_mb": round(peak_rss_mb()), "out": out}), flush=True)


def main():
    pcd = o3d.io.read_point_cloud(sys.argv[1])
    dump = sys.argv[2] if len(sys.argv) > 2 else None
    n = len(pcd.points)
    stage(n, "voxel_2cm", lambda: f"{len(pcd.voxel_down_sample(0.02).points)} points")
    kept = []

    def sor():
        kept.append(pcd.remove_statistical_outlier(16, 1.0)[1])
        return f"{n - len(kept[0])} removed"

    stage(n, "sor_k16", sor)

    def normals():
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
        return f"{len(pcd.normals)} normals"

    stage(n, "normals_k16", normals)
    if dump:
        import numpy as np
        np.asarray(kept[0], dtype=np.uint32).tofile(f"{dump}/open3d_sor_kept.u32")
        np.asarray(pcd.normals, dtype=np.float32).tofile(f"{dump}/open3d_normals.f32")


if __name__ == "__main__":
    main()
