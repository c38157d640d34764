# obstacle_mapper + sim_base checks, sourced by tests/interop/run.sh (uses its variables and
# helpers). The graph: sim_base (the simulated Ridgeback in the FZK-Haus scenario, publishing
# the BIM map on /map as the stand-in for map_builder), obstacle_mapper, station_planner, a
# recorder, and nav_goals driving the scenario's route through /navigate_to_pose.
CHECKS=(t_obstacles_live_graph t_obstacles_reset_service)

OB_SCN=$ROOT/launch_configs/params/sim_base_fzk.yaml
# Like run.sh's bg, but GNU timeout without --foreground passes a signal on twice (to the
# child and to its process group), and the runtime takes a second SIGINT as "exit now"
# (code 130): these processes get exactly one.
obg() { timeout --foreground 150 "$@" & }

t_obstacles_live_graph() {  # hidden obstacles appear in /map_updated, the planner re-plans around them
  local bag=$WORK/obstacles.mcap
  obg "$BIMSCAN" bag record /map /map_updated /scan_stations /obstacles /obstacle_mapper/gate \
    /sim/ground_truth /scan /tf /tf_static -o "$bag" --duration 115
  local rec=$!
  obg "$BIN/obstacle_mapper" --ros-args -p publish_period_s:=3.0
  local om=$!
  obg "$BIN/station_planner"
  local sp=$!
  sleep 2
  obg "$BIN/sim_base" --ros-args -p scenario:="$OB_SCN" -p time_scale:=2.0
  local sb=$!
  sleep 2
  timeout 100 "$BIN/nav_goals" --ros-args -p scenario:="$OB_SCN"; local r=$?
  echo "nav_goals rc=$r"
  sleep 10   # the last /map_updated (3 s period) and the planner's re-plan on it
  kill -INT $sb $om $sp; wait $sb; local rsb=$?; wait $om; local rom=$?; wait $sp; local rsp=$?
  kill -INT $rec; wait $rec; local rrec=$?
  echo "sim_base rc=$rsb obstacle_mapper rc=$rom station_planner rc=$rsp recorder rc=$rrec"
  [ $r = 0 ] && [ $rsb = 0 ] && [ $rom = 0 ] && [ $rsp = 0 ] && [ $rrec = 0 ] || return 1
  "$PY" - "$bag" "$OB_SCN" <<'PYEOF' || return 1
import math, sys, yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
bag, scn = sys.argv[1], yaml.safe_load(open(sys.argv[2]))
last, plans, gate, first_upd = {}, [], [], None
map_odom, odom_base, truth = [], [], {}
def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
stamp_of = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9
with open(bag, "rb") as f:
    for _, ch, m, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        t = ch.topic
        if t in ("/map", "/map_updated"):
            last[t] = msg
            if t == "/map_updated" and first_upd is None:
                first_upd = m.log_time
        elif t == "/scan_stations":
            plans.append((m.log_time, msg))
        elif t == "/obstacle_mapper/gate":
            gate.append(list(msg.data))
        elif t == "/tf":
            for tr in msg.transforms:
                v = (stamp_of(tr.header), tr.transform.translation.x, tr.transform.translation.y, yaw_of(tr.transform.rotation))
                if (tr.header.frame_id, tr.child_frame_id) == ("map", "odom"):
                    map_odom.append(v)
                elif (tr.header.frame_id, tr.child_frame_id) == ("odom", "base_link"):
                    odom_base.append(v)
        elif t == "/sim/ground_truth":
            p = msg.pose.pose
            truth[round(stamp_of(msg.header), 4)] = (p.position.x, p.position.y, yaw_of(p.orientation))
for t in ("/map", "/map_updated"):
    assert t in last, f"no {t} recorded"
base, upd = last["/map"], last["/map_updated"]
info = upd.info
assert (info.width, info.height, info.resolution) == (base.info.width, base.info.height, base.info.resolution), "map_updated is not on the map's grid"
w, res, ox, oy = info.width, info.resolution, info.origin.position.x, info.origin.position.y
new = [i for i, (a, b) in enumerate(zip(base.data, upd.data)) if b >= 65 and a < 65]
def inside(shape, x, y, pad):
    kind, s = next(iter(shape.items()))
    cx, cy = s["center"]
    if kind == "cylinder":
        return math.hypot(x - cx, y - cy) <= s["radius"] + pad
    c, si = math.cos(s.get("yaw", 0.0)), math.sin(s.get("yaw", 0.0))
    lx, ly = c * (x - cx) + si * (y - cy), -si * (x - cx) + c * (y - cy)
    return abs(lx) <= s["size"][0] / 2 + pad and abs(ly) <= s["size"][1] / 2 + pad
shapes = scn["world"]["obstacles"]
centre = lambda i: (ox + (i % w + 0.5) * res, oy + (i // w + 0.5) * res)
found = [any(inside(s, *centre(i), res * 1.5) for i in new) for s in shapes]
off = [i for i in new if not any(inside(s, *centre(i), res * 1.5) for s in shapes)]
precision = 1 - len(off) / max(1, len(new))
print(f"/map_updated: {len(new)} obstacle cells, precision {precision:.3f} (within one cell); hidden obstacles found {sum(found)}/{len(found)}")
acc = sum(1 for g in gate if g[4] == 1.0)
print(f"~/gate: {len(gate)} verdicts, {acc} accepted, {len(gate) - acc} rejected")
# Gate against the ground truth: the pose TF gave at each scan's stamp (map -> odom
# interpolated as the mapper looks it up) vs the simulator's true pose.
import bisect
def interp(samples, t):
    ts = [s[0] for s in samples]
    i = bisect.bisect_left(ts, t)
    if i == 0 or i >= len(ts):
        j = min(max(i, 0), len(ts) - 1)
        return samples[j][1:] if abs(ts[j] - t) <= 0.1 else None
    (t0, *a), (t1, *b) = samples[i - 1], samples[i]
    f = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
    dyaw = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * dyaw)
map_odom.sort(); odom_base.sort()
faulty = faulty_rej = good = good_acc = 0
for st, ratio, valid, on_wall, accepted in gate:
    mo, ob, tr = interp(map_odom, st), interp(odom_base, st), truth.get(round(st, 4))
    if mo is None or ob is None or tr is None:
        continue
    c, s_ = math.cos(mo[2]), math.sin(mo[2])
    bx, by, byaw = mo[0] + c * ob[0] - s_ * ob[1], mo[1] + s_ * ob[0] + c * ob[1], mo[2] + ob[2]
    err_m = math.hypot(bx - tr[0], by - tr[1])
    err_deg = abs(math.degrees(math.atan2(math.sin(byaw - tr[2]), math.cos(byaw - tr[2]))))
    if err_m >= 0.10 or err_deg >= 3.0:
        faulty += 1; faulty_rej += accepted == 0.0
    elif err_m < 0.03 and err_deg < 1.0:
        good += 1; good_acc += accepted == 1.0
print(f"gate vs ground truth: faulty {faulty}, rejected {100 * faulty_rej / max(1, faulty):.2f} %; well-localized {good}, accepted {100 * good_acc / max(1, good):.2f} %")
assert faulty > 300 and faulty_rej / faulty >= 0.99, "faulty scans not rejected"
assert good > 1500 and good_acc / good >= 0.95, "well-localized scans not accepted"
assert all(found), f"obstacles missing from /map_updated: {[s for s, f in zip(shapes, found) if not f]}"
assert precision >= 0.95, f"precision {precision:.3f}"
assert len(gate) > 500 and 0 < len(gate) - acc < len(gate) / 2, "gate verdicts implausible"
replans = [p for t, p in plans if first_upd is not None and t > first_upd]
assert replans, f"no plan after the first /map_updated ({len(plans)} plans in all)"
stations = replans[-1].stations
occupied = lambda x, y: upd.data[int((y - oy) / res) * w + int((x - ox) / res)] >= 65
on_obstacle = [(s.id, round(s.pose.position.x, 2), round(s.pose.position.y, 2)) for s in stations
               if occupied(s.pose.position.x, s.pose.position.y)
               or any(inside(sh, s.pose.position.x, s.pose.position.y, 0.4) for sh in shapes)]
print(f"{len(plans)} plans, {len(replans)} after /map_updated; last: {len(stations)} stations, wall coverage {replans[-1].wall_coverage:.3f}")
assert stations, "the re-plan has no station"
assert not on_obstacle, f"stations on or within 0.4 m of an obstacle: {on_obstacle}"
PYEOF
  # The same recorded drive, offline: `bimscan obstacles` over the bag the graph produced.
  local map=${OB_SCN%/*}/$(awk '/^map:/ {print $2}' "$OB_SCN")
  "$BIMSCAN" obstacles --map "$map" --bag "$bag" -o "$WORK/obstacles_offline" || return 1
  head -1 "$WORK/obstacles_offline/gate.csv" | grep -qx "stamp,ratio,accepted" || { echo "gate.csv header"; return 1; }
  for f in map_updated.yaml map_updated.pgm map_updated.png; do
    [ -s "$WORK/obstacles_offline/$f" ] || { echo "missing $f"; return 1; }
  done
}

t_obstacles_reset_service() {  # ~/reset (std_srvs/Trigger) called as rmw_cyclonedds does
  BIMSCAN_SERVICE_MAPPING=cyclone obg "$BIN/obstacle_mapper"
  local om=$!; sleep 2
  cat >"$WORK/trigger.py" <<'PYEOF'
import sys, time
from dataclasses import dataclass
import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct
from cyclonedds.domain import DomainParticipant
from common import DOMAIN, service_endpoints

@dataclass
class Trigger_Request_(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    client_guid: t.uint64 = 0
    seq: t.int64 = 0
    structure_needs_at_least_one_member: t.uint8 = 0

@dataclass
class Trigger_Response_(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    client_guid: t.uint64 = 0
    seq: t.int64 = 0
    success: bool = False
    message: str = ""

want = sys.argv[1] == "true"
dp = DomainParticipant(DOMAIN)
ends = service_endpoints(dp, "obstacle_mapper/reset", Trigger_Request_, Trigger_Response_, 20)
assert ends is not None, "service /obstacle_mapper/reset not found"
w, r, guid = ends
w.write(Trigger_Request_(client_guid=guid, seq=1))
t0 = time.time()
while time.time() - t0 < 10:
    for rep in r.take(10):
        if rep.client_guid == guid and rep.seq == 1:
            print(f"reset: success={rep.success} message={rep.message!r}")
            sys.exit(0 if rep.success == want else 1)
    time.sleep(0.01)
print("reset: no reply"); sys.exit(1)
PYEOF
  # before any /map there is nothing to reset: refused, with the reason
  (cd "$PYDIR" && PYTHONPATH="$PYDIR" timeout 40 "$PY" "$WORK/trigger.py" false); local r1=$?
  obg "$BIN/sim_base" --ros-args -p scenario:="$OB_SCN" -p drive_route:=true -p time_scale:=2.0
  local sb=$!; sleep 8
  (cd "$PYDIR" && PYTHONPATH="$PYDIR" timeout 40 "$PY" "$WORK/trigger.py" true) | tee "$WORK/reset.out"; local r2=${PIPESTATUS[0]}
  kill -INT $sb $om; wait $sb; local rsb=$?; wait $om; local rom=$?
  echo "before map rc=$r1 after rc=$r2 sim_base rc=$rsb obstacle_mapper rc=$rom"
  grep -Eq "reset after [1-9][0-9]* scans" "$WORK/reset.out" || { echo "reset did not report the scans it forgot"; return 1; }
  [ $r1 = 0 ] && [ $r2 = 0 ] && [ $rsb = 0 ] && [ $rom = 0 ]
}
