"""Output agreement of the cloud stages: bimscan vs PCL (and Open3D where it has the stage).

Usage: compare.py DUMP_DIR N   (the files written by cloud_stages --write-dir, pcl_stages and
open3d_stages.py into DUMP_DIR). Prints one JSON line per comparison.
"""
import json
import os
import sys

import numpy as np


def load(d, name, dtype):
    p = os.path.join(d, name)
    return np.fromfile(p, dtype=dtype) if os.path.exists(p) else None


def removed_set(kept, n):
    mask = np.ones(n, bool)
    mask[kept] = False
    return mask


def main():
    d, n = sys.argv[1], int(sys.argv[2])
    out = {"n": n}
    b_kept = load(d, "bimscan_sor_kept.u32", np.uint32)
    for peer in ("pcl", "open3d"):
        p_kept = load(d, f"{peer}_sor_kept.u32", np.uint32)
        if b_kept is None or p_kept is None:
            continue
        rb, rp = removed_set(b_kept, n), removed_set(p_kept, n)
        out[f"sor_removed_bimscan"] = int(rb.sum())
        out[f"sor_removed_{peer}"] = int(rp.sum())
        out[f"sor_removed_both_{peer}"] = int((rb & rp).sum())
        out[f"sor_differ_{peer}"] = int((rb ^ rp).sum())
    b_nc = load(d, "bimscan_normals.f32", np.float32)
    if b_nc is not None:
        b_nc = b_nc.reshape(-1, 4)
        for peer, name, width in (("pcl", "pcl_normals.f32", 4), ("open3d", "open3d_normals.f32", 3)):
            p_nc = load(d, name, np.float32)
            if p_nc is None:
                continue
            p_nc = p_nc.reshape(-1, width)
            cos = np.abs(np.sum(b_nc[:, :3] * p_nc[:, :3], axis=1))
            ok = np.isfinite(cos)
            ang = np.degrees(np.arccos(np.clip(cos[ok], 0, 1)))
            out[f"normals_median_deg_{peer}"] = round(float(np.median(ang)), 5)
            out[f"normals_over_1deg_{peer}"] = int((ang > 1.0).sum())
            if width == 4:
                dc = np.abs(b_nc[:, 3] - p_nc[:, 3])
                out[f"curvature_max_abs_diff_{peer}"] = float(np.nanmax(dc))
    b_knn = load(d, "bimscan_knn16_every100.i32", np.int32)
    p_knn = load(d, "pcl_knn16_every100.i32", np.int32)
    if b_knn is not None and p_knn is not None and len(b_knn) == len(p_knn):
        b, p = b_knn.reshape(-1, 16), p_knn.reshape(-1, 16)
        same = sum(set(x) == set(y) for x, y in zip(b.tolist(), p.tolist()))
        out["knn16_queries"] = len(b)
        out["knn16_same_set_pcl"] = int(same)
    b_lab = load(d, "bimscan_rg_labels.i32", np.int32)
    p_lab = load(d, "pcl_rg_labels.i32", np.int32)
    if b_lab is not None and p_lab is not None:
        out["rg_segments_bimscan"] = int(b_lab.max() + 1)
        out["rg_segments_pcl"] = int(p_lab.max() + 1)
        # Best one-to-one overlap: for each bimscan segment the PCL segment holding most of it.
        agree = 0
        for s in range(b_lab.max() + 1):
            m = b_lab == s
            vals, counts = np.unique(p_lab[m], return_counts=True)
            counts = np.where(vals >= 0, counts, 0)
            agree += int(counts.max()) if len(counts) else 0
        agree += int(((b_lab < 0) & (p_lab < 0)).sum())
        out["rg_points_same_segment"] = agree
        out["rg_points_differ"] = n - agree
    print(json.dumps(out))


if __name__ == "__main__":
    main()
