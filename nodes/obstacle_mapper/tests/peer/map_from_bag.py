"""Builds a reference map for a real bag that has no BIM map: the occupied cells hit by
the scans of the first SECONDS of the drive, placed with the bag's own TF (odom frame),
free space along the rays. Independent of bimscan (rosbags decodes the bag).

usage: map_from_bag.py BAG SCAN_TOPIC SECONDS OUT.yaml
"""
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

bag, topic, seconds, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), Path(sys.argv[4])
RES = 0.05


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
    static = {}
    odom = []  # (t, x, y, yaw) of odom -> base_link
    scans = []
    conns = [c for c in r.connections if c.topic in ("/tf", "/tf_static", topic)]
    t0 = None
    for c, _, raw in r.messages(connections=conns):
        m = r.deserialize(raw, c.msgtype)
        if c.topic == topic:
            t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            t0 = t if t0 is None else t0
            if t - t0 <= seconds:
                scans.append((t, m.header.frame_id, m.angle_min, m.angle_increment, m.range_min, m.range_max, np.array(m.ranges)))
            continue
        for tr in m.transforms:
            tt = tr.transform.translation
            pose = (tt.x, tt.y, yaw_of(tr.transform.rotation))
            if c.topic == "/tf_static":
                static[tr.child_frame_id] = (tr.header.frame_id, pose)
            elif tr.header.frame_id == "odom" and tr.child_frame_id == "base_link":
                odom.append((tr.header.stamp.sec + tr.header.stamp.nanosec * 1e-9,) + pose)
    odom.sort()
    ot = np.array([o[0] for o in odom])
    pts, origins = [], []
    for t, frame, amin, ainc, rmin, rmax, ranges in scans:
        i = np.searchsorted(ot, t)
        if i == 0 or i >= len(ot):
            continue
        _, bx, by, byaw = odom[i]
        parent, (lx, ly, lyaw) = static[frame]
        assert parent == "base_link", parent
        ox, oy, oyaw = bx + math.cos(byaw) * lx - math.sin(byaw) * ly, by + math.sin(byaw) * lx + math.cos(byaw) * ly, byaw + lyaw
        a = oyaw + amin + ainc * np.arange(len(ranges))
        ok = np.isfinite(ranges) & (ranges >= rmin) & (ranges <= min(rmax, 8.0))
        pts.append(np.stack([ox + ranges[ok] * np.cos(a[ok]), oy + ranges[ok] * np.sin(a[ok])], 1))
        origins.append(np.repeat([[ox, oy]], ok.sum(), 0))
    pts, origins = np.concatenate(pts), np.concatenate(origins)
    lo = np.floor(pts.min(0) - 1.0)
    hi = np.ceil(pts.max(0) + 1.0)
    w, h = int((hi[0] - lo[0]) / RES), int((hi[1] - lo[1]) / RES)
    hits = np.zeros((h, w), int)
    free = np.zeros((h, w), int)
    for (px, py), (ox, oy) in zip(pts, origins):
        n = int(math.hypot(px - ox, py - oy) / (RES / 2))
        for k in range(n - 2):
            f = k / max(n, 1)
            c, rr = int((ox + f * (px - ox) - lo[0]) / RES), int((oy + f * (py - oy) - lo[1]) / RES)
            free[rr, c] += 1
        hits[int((py - lo[1]) / RES), int((px - lo[0]) / RES)] += 1
    grid = np.full((h, w), 205, np.uint8)
    grid[free > 0] = 254
    grid[hits >= 3] = 0
    out.parent.mkdir(parents=True, exist_ok=True)
    pgm = out.with_suffix(".pgm")
    with open(pgm, "wb") as f:
        f.write(f"P5\n{w} {h}\n255\n".encode())
        f.write(grid[::-1].tobytes())
    out.write_text(
        f"image: {pgm.name}\nmode: trinary\nresolution: {RES}\norigin: [{lo[0]}, {lo[1]}, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    print(f"{len(scans)} scans, {len(pts)} returns -> {w}x{h} map, {int((hits >= 3).sum())} occupied cells")
