"""Cyclone DDS subscriber, joining LATE: checks what a bimscan talker published, field by field.

  listener.py TIMEOUT_S
Checks: latched rt/map == reference; rt/tf_static is ONE message holding both static
transforms; a rt/scan LaserScan == reference scan of its sequence; a rt/cloud_tile PointCloud2
== reference tile; chatter arrives. Exit 0 only if every check passes.
"""
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from common import DEFAULT, DOMAIN, LATCHED, SENSOR, TILES, report
from reference import ref_map, ref_scan, ref_static_transforms, ref_tile
from ros_types import LaserScan_, OccupancyGrid_, PointCloud2_, String_, TFMessage_

timeout = float(sys.argv[1]) if len(sys.argv) > 1 else 20
dp = DomainParticipant(DOMAIN)
readers = {
    "map": DataReader(dp, Topic(dp, "rt/map", OccupancyGrid_, qos=LATCHED), qos=LATCHED),
    "tf_static": DataReader(dp, Topic(dp, "rt/tf_static", TFMessage_, qos=LATCHED), qos=LATCHED),
    "scan": DataReader(dp, Topic(dp, "rt/scan", LaserScan_, qos=SENSOR), qos=SENSOR),
    "tile": DataReader(dp, Topic(dp, "rt/cloud_tile", PointCloud2_, qos=TILES), qos=TILES),
    "chatter": DataReader(dp, Topic(dp, "rt/chatter", String_, qos=DEFAULT), qos=DEFAULT),
}
got = {k: [] for k in readers}
t0 = time.time()
want_tile = ref_tile(1000)
while time.time() - t0 < timeout:
    for k, r in readers.items():
        got[k].extend(r.take(10))
    if all(got.values()):
        break
    time.sleep(0.02)
ok = True
ok &= report(len(got["map"]) == 1 and got["map"][0] == ref_map(),
             f"late-joiner rt/map equals the reference ({len(got['map'])} received)")
tfs = got["tf_static"]
ok &= report(len(tfs) == 1 and sorted(tfs[0].transforms, key=lambda x: x.child_frame_id)
             == ref_static_transforms(),
             f"rt/tf_static is one accumulated TFMessage with both transforms ({len(tfs)} messages)")
scans_ok = [s for s in got["scan"] if s == ref_scan(s.header.stamp.sec - 1_700_000_100)]
ok &= report(bool(scans_ok) and len(scans_ok) == len(got["scan"]),
             f"LaserScan field by field: {len(scans_ok)}/{len(got['scan'])} equal the reference")
tiles_ok = [c for c in got["tile"] if c == want_tile]
ok &= report(bool(tiles_ok) and len(tiles_ok) == len(got["tile"]),
             f"PointCloud2 tile field by field: {len(tiles_ok)}/{len(got['tile'])} equal the reference")
ok &= report(bool(got["chatter"]), f"chatter: {[c.data for c in got['chatter']][:3]}")
print("py-listener:", "PASS" if ok else "FAIL", f"after {time.time() - t0:.1f} s", flush=True)
sys.exit(0 if ok else 1)
