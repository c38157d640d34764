"""The known-answer messages of nodes/runtime/src/reference.rs, built independently in Python."""
import math
import struct

from ros_types import (Header_, LaserScan_, MapMetaData_, OccupancyGrid_, Point_, PointCloud2_,
                       PointField_, Pose_, Quaternion_, Time_, Transform_, TransformStamped_,
                       Vector3_)


def f32(x):
    """The float32 nearest to x, as Python float (what a float32 field decodes to)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def ref_map():
    w, h = 200, 100
    data = [(-1 if i % 7 == 0 else 100 if i % 7 == 1 else 0) for i in range(w * h)]
    return OccupancyGrid_(
        header=Header_(stamp=Time_(1_700_000_000, 42), frame_id="map"),
        info=MapMetaData_(map_load_time=Time_(1_700_000_000, 7), resolution=f32(0.05), width=w,
                          height=h, origin=Pose_(Point_(-5.0, -2.5, 0.0), Quaternion_(0.0, 0.0, 0.0, 1.0))),
        data=data)


def ref_scan(seq):
    n = 1081
    return LaserScan_(
        header=Header_(stamp=Time_(1_700_000_100 + seq, 0), frame_id="laser"),
        angle_min=-2.25, angle_max=2.25, angle_increment=f32(4.5 / 1080.0),
        time_increment=1.0 / 65536.0, scan_time=f32(0.025), range_min=0.0625, range_max=10.0,
        ranges=[0.5 + ((i + seq) % 100) / 8.0 for i in range(n)],
        intensities=[float(i % 256) for i in range(n)])


def ref_tile(n):
    fields = [PointField_(name, off, 7, 1) for name, off in (("x", 0), ("y", 4), ("z", 8), ("intensity", 12))]
    data = bytearray()
    for i in range(n):
        data += struct.pack("<4f", (i % 100) * 0.125, ((i // 100) % 100) * 0.125, (i // 10_000) * 0.125,
                            float(i % 4096))
    return PointCloud2_(header=Header_(stamp=Time_(1_700_000_200, 500), frame_id="map"), height=1, width=n,
                        fields=fields, is_bigendian=False, point_step=16, row_step=16 * n,
                        data=list(data), is_dense=True)


def ref_static_transforms():
    s = math.sqrt(0.5)
    return [
        TransformStamped_(Header_(Time_(1_700_000_000, 0), "base_link"), "laser",
                          Transform_(Vector3_(0.25, 0.0, 0.25), Quaternion_(0.0, 0.0, 0.0, 1.0))),
        TransformStamped_(Header_(Time_(1_700_000_000, 0), "base_link"), "scanner_mount",
                          Transform_(Vector3_(0.0, 0.0, 0.875), Quaternion_(0.0, 0.0, s, s))),
    ]
