"""Shared setup of the Cyclone DDS (Python) peers: the netns guard, domain and ROS 2 QoS."""
import os
import sys

# Never start DDS unless loopback is the only interface (/proc/net/dev is per network namespace).
_IFS = [l.split(":")[0].strip() for l in open("/proc/net/dev").read().splitlines()[2:] if ":" in l]
if _IFS != ["lo"]:
    sys.exit(f"REFUSING to start DDS: interfaces {_IFS} are visible; run inside tests/netns.sh")

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

DOMAIN = int(os.environ.get("ROS_DOMAIN_ID", "0"))
# What rmw and RustDDS put on the wire for these plain structs.
XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
RELIABLE = Policy.Reliability.Reliable(duration(seconds=1))


def qos(reliable=True, transient_local=False, depth=10):
    return Qos(
        RELIABLE if reliable else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        XCDR1,
    )


LATCHED = qos(True, True, 1)          # /map, /tf_static
DEFAULT = qos(True, False, 10)        # ordinary topics, services
SENSOR = qos(False, False, 5)         # /scan
TF = qos(True, False, 100)            # /tf
TILES = qos(True, False, 16)          # /cloud_tile


def report(ok, what):
    print(("PASS " if ok else "FAIL ") + what, flush=True)
    return ok


def service_endpoints(dp, service, req_type, resp_type, timeout):
    """Request writer, reply reader and client guid of a service called the way
    rmw_cyclonedds does (rq/<svc>Request, rr/<svc>Reply); None when the server does not
    show up within `timeout` seconds."""
    import time
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    w = DataWriter(dp, Topic(dp, f"rq/{service}Request", req_type, qos=DEFAULT), qos=DEFAULT)
    r = DataReader(dp, Topic(dp, f"rr/{service}Reply", resp_type, qos=DEFAULT), qos=DEFAULT)
    t0 = time.time()
    while not (w.get_matched_subscriptions() and r.get_matched_publications()):
        if time.time() - t0 > timeout:
            return None
        time.sleep(0.05)
    time.sleep(0.5)  # let the server's reply writer match our reader too
    return w, r, w.get_instance_handle() & 0xFFFFFFFFFFFFFFFF
