"""Calls a bimscan nav_msgs/GetMap service the way rmw_cyclonedds_cpp does.

rmw_cyclonedds puts a 16-byte header IN the payload of every request and reply:
    struct cdds_request_header { uint64 guid; int64 seq; }
guid = the client's request-writer instance handle, seq = a per-client counter; the server
echoes it and the client keeps replies carrying its own guid and seq. Topics: rq/<svc>Request,
rr/<svc>Reply, reliable, volatile, keep last 10.

  getmap_client.py SERVICE CALLS TIMEOUT_S [--expect-fail]
"""
import sys
import time

from cyclonedds.domain import DomainParticipant

from common import DOMAIN, service_endpoints
from reference import ref_map
from ros_types import GetMap_Request_, GetMap_Response_

service, calls, timeout = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
expect_fail = "--expect-fail" in sys.argv
dp = DomainParticipant(DOMAIN)
ends = service_endpoints(dp, service, GetMap_Request_, GetMap_Response_, timeout)
if ends is None:
    print("py-getmap-client: FAIL service not found", flush=True)
    sys.exit(1)
w, r, guid = ends
good = 0
want = ref_map()
for seq in range(1, calls + 1):
    t1 = time.time()
    w.write(GetMap_Request_(client_guid=guid, seq=seq))
    reply = None
    while reply is None and time.time() - t1 < 5:
        for rep in r.take(10):
            # ros2-client writes the sequence number as (high i32, low u32), rmw_cyclonedds as one
            # int64; the server echoes the header unchanged, so compare what we sent.
            if rep.client_guid == guid and rep.seq == seq:
                reply = rep
        time.sleep(0.002)
    ok = reply is not None and reply.map == want
    print(f"py-getmap-client: seq={seq} -> {'map equal to the reference' if ok else 'NO/BAD reply'} "
          f"({1e3 * (time.time() - t1):.1f} ms)", flush=True)
    good += ok
passed = good == calls
if expect_fail:
    print("py-getmap-client:", "PASS (wrong mapping fails as documented)" if good == 0 else "FAIL: wrong mapping answered", flush=True)
    sys.exit(0 if good == 0 else 1)
print("py-getmap-client:", "PASS" if passed else "FAIL", f"{good}/{calls}", flush=True)
sys.exit(0 if passed else 1)
