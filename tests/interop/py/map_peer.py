"""Cyclone DDS peer for the map_builder node: late-joining /map subscriber and GetMap client.

  map_peer.py MAP_YAML TIMEOUT_S [GETMAP_SERVICE [empty]]

MAP_YAML is the Nav2 map that `bimscan map` wrote for the same model and storey (an
independent path: files, read here with PIL/yaml the way Nav2's map_server reads them).
Checks: rt/map arrives although the node published it before we existed (transient local),
its size, resolution, origin and every cell equal the file's trinary values; then a GetMap
call the way rmw_cyclonedds does (16-byte header in the payload) returns the same grid, or,
with `empty`, the empty map the node answers when the grid is too large for a service reply
over RustDDS 0.15.1 (bimscan_runtime::MAX_SERVICE_REPLY_BYTES).
"""
import pathlib
import sys
import time

import yaml
from PIL import Image
from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from common import DOMAIN, LATCHED, report, service_endpoints
from ros_types import GetMap_Request_, GetMap_Response_, OccupancyGrid_

map_yaml, timeout = pathlib.Path(sys.argv[1]), float(sys.argv[2])
service = sys.argv[3] if len(sys.argv) > 3 else "map_server/map"
expect_empty = len(sys.argv) > 4 and sys.argv[4] == "empty"


def nav2_cells(path):
    """The trinary cells of a Nav2 map, row 0 at the bottom as in nav_msgs/OccupancyGrid."""
    meta = yaml.safe_load(path.read_text())
    img = Image.open(path.parent / meta["image"])
    w, h = img.size
    px = img.load()
    occ, free, neg = meta["occupied_thresh"], meta["free_thresh"], meta["negate"]
    cells = []
    for r in range(h):
        for c in range(w):
            v = px[c, h - 1 - r]
            p = v / 255.0 if neg else (255 - v) / 255.0
            cells.append(100 if p > occ else 0 if p < free else -1)
    return meta, w, h, cells


meta, w, h, want = nav2_cells(map_yaml)
dp = DomainParticipant(DOMAIN)
reader = DataReader(dp, Topic(dp, "rt/map", OccupancyGrid_, qos=LATCHED), qos=LATCHED)
got = []
t0 = time.time()
while not got and time.time() - t0 < timeout:
    got.extend(reader.take(1))
    time.sleep(0.02)
ok = report(len(got) == 1, f"late-joiner rt/map received ({len(got)})")
if got:
    m = got[0]
    ok &= report(m.header.frame_id == "map", f"frame_id {m.header.frame_id!r}")
    ok &= report((m.info.width, m.info.height) == (w, h), f"size {m.info.width}x{m.info.height} vs file {w}x{h}")
    ok &= report(abs(m.info.resolution - meta["resolution"]) < 1e-6, f"resolution {m.info.resolution}")
    ok &= report(abs(m.info.origin.position.x - meta["origin"][0]) < 1e-6
                 and abs(m.info.origin.position.y - meta["origin"][1]) < 1e-6, "origin equals the file's")
    same = sum(a == b for a, b in zip(m.data, want))
    ok &= report(len(m.data) == len(want) and same == len(want),
                 f"cells equal to the Nav2 file: {same}/{len(want)} "
                 f"(occupied {sum(v == 100 for v in m.data)}, free {sum(v == 0 for v in m.data)})")

ends = service_endpoints(dp, service, GetMap_Request_, GetMap_Response_, timeout)
if ends is None:
    print(f"py-map-peer: FAIL service {service} not found", flush=True)
    sys.exit(1)
w_req, r_rep, guid = ends
w_req.write(GetMap_Request_(client_guid=guid, seq=1))
reply = None
t2 = time.time()
while reply is None and time.time() - t2 < 10:
    for rep in r_rep.take(10):
        if rep.client_guid == guid and rep.seq == 1:
            reply = rep
    time.sleep(0.01)
if expect_empty:
    ok &= report(reply is not None and reply.map.info.width == 0 and not reply.map.data,
                 f"GetMap on {service} answers an empty map for a grid too large for a reply")
else:
    ok &= report(reply is not None and bool(got) and reply.map.data == got[0].data
                 and reply.map.info == got[0].info,
                 f"GetMap on {service} (Cyclone request header) returns the same map")
print("py-map-peer:", "PASS" if ok else "FAIL", flush=True)
sys.exit(0 if ok else 1)
