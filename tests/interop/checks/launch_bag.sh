# Launcher and bag checks, sourced by tests/interop/run.sh (uses its variables and helpers).
CHECKS=(t_launch_graph t_launch_sigint t_launch_files_equivalent t_bag_record_play)

t_launch_graph() {  # the required listener passes, then the launcher stops the talker cleanly
  (cd "$ROOT" && timeout 120 "$BIMSCAN" launch launch_configs/demo.yaml --grace 5) >"$WORK/launch.out" 2>&1
  local r=$?; cat "$WORK/launch.out"
  [ $r = 0 ] || return 1
  grep -q "^\[listener\] PASS listener" "$WORK/launch.out" || { echo "no prefixed listener PASS"; return 1; }
  grep -q "stopping: required node listener exited" "$WORK/launch.out" || return 1
  grep -q "\[launch\] talker stopped" "$WORK/launch.out" || { echo "talker was not stopped"; return 1; }
  ! pgrep -f "runtime_demo talker" >/dev/null || { echo "talker still running"; return 1; }
}

t_launch_sigint() {  # Ctrl-C reaches the launcher, every child stops, exit status 0
  cat >"$WORK/only_talker.yaml" <<YAML
launch:
  - node:
      exec: $DEMO
      args: talker
      name: lone_talker
      param:
        - {name: count, value: 100000}
        - {name: period_ms, value: 100}
YAML
  timeout --foreground 60 "$BIMSCAN" launch "$WORK/only_talker.yaml" --grace 5 >"$WORK/sigint.out" 2>&1 &
  local l=$!; sleep 3
  kill -INT $l; wait $l; local r=$?; cat "$WORK/sigint.out"
  [ $r = 0 ] || { echo "launcher exit $r"; return 1; }
  grep -q "stopping: SIGINT/SIGTERM received" "$WORK/sigint.out" || return 1
  grep -q "\[launch\] lone_talker stopped: exit status: 0" "$WORK/sigint.out" || return 1
  ! pgrep -f "lone_talker" >/dev/null || { echo "child left running"; return 1; }
}

t_launch_files_equivalent() {  # the ROS 2 XML launch file declares what the YAML one does
  "$PY" - "$ROOT/launch_configs" <<'PYEOF'
import sys, yaml, xml.etree.ElementTree as ET, pathlib
d = pathlib.Path(sys.argv[1]); bad = 0
for y in sorted(d.glob("*.yaml")):
    x = y.with_suffix(".launch.xml")
    if not x.exists():
        print(f"FAIL {y.name}: no {x.name}"); bad += 1; continue
    ynodes = [n["node"] for n in yaml.safe_load(y.read_text())["launch"]]
    xnodes = ET.parse(x).getroot().findall("node")
    def norm_y(n):
        params = [("file", pathlib.Path(p["from"]).name) if "from" in p else (p["name"], str(p["value"]).lower()) for p in n.get("param", [])]
        args = n.get("args", ""); args = " ".join(args) if isinstance(args, list) else args
        return (pathlib.Path(n["exec"]).name, n.get("name"), n.get("namespace"), args, params,
                [(r["from"], r["to"]) for r in n.get("remap", [])], bool(n.get("respawn", False)))
    def norm_x(n):
        params = [("file", pathlib.Path(p.get("from")).name) if p.get("from") else (p.get("name"), p.get("value").lower()) for p in n.findall("param")]
        return (n.get("exec"), n.get("name"), n.get("namespace"), n.get("args", ""), params,
                [(r.get("from"), r.get("to")) for r in n.findall("remap")], n.get("respawn") == "true")
    a, b = [norm_y(n) for n in ynodes], [norm_x(n) for n in xnodes]
    if a != b:
        print(f"FAIL {y.name} vs {x.name}:\n  {a}\n  {b}"); bad += 1
    else:
        print(f"{y.name} == {x.name}: {len(a)} nodes")
sys.exit(1 if bad else 0)
PYEOF
}

t_bag_record_play() {  # record a running graph, check it with two independent readers, play it
  local bag=$WORK/demo.mcap
  # recorder first (like `ros2 bag record`, it cannot catch what was sent before it matched)
  bg "$BIMSCAN" bag record -a -o "$bag" --duration 6
  local rec=$!; sleep 1.5
  bg "$DEMO" talker --ros-args -p count:=20 -p period_ms:=100 -p linger_s:=1
  local t=$!
  wait $t; wait $rec || { echo "recorder failed"; return 1; }
  "$PY" - "$bag" <<'PYEOF' || return 1
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
import pathlib
path = sys.argv[1]
counts, chatter, maps = {}, [], []
with open(path, "rb") as f:
    for schema, channel, message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic == "/chatter": chatter.append(msg.data)
        if channel.topic == "/map": maps.append((msg.info.width, msg.info.height, sum(msg.data), msg.header.stamp.nanosec))
print("mcap-ros2-support:", counts)
assert maps == [(200, 100, 282842, 42)], maps
# in order, none missing after the first, and only the first few (before matching) absent
seq = [int(c.split()[1]) for c in chatter]
assert seq and seq == list(range(seq[0], 20)) and seq[0] <= 5, chatter
# /tf_static: the accumulated message once or twice (a subscriber matched before the
# second send gets both, as with tf2_ros); the last one holds every static frame
assert counts.get("/tf_static") in (1, 2) and counts.get("/scan", 0) >= 12 and counts.get("/cloud_tile", 0) >= 12, counts
store = get_typestore(Stores.ROS2_JAZZY)
with AnyReader([pathlib.Path(path)], default_typestore=store) as r:
    n, statics = {}, []
    for conn, ts, raw in r.messages():
        m = r.deserialize(raw, conn.msgtype); n[conn.topic] = n.get(conn.topic, 0) + 1
        if conn.topic == "/tf_static":
            statics.append(sorted(t.child_frame_id for t in m.transforms))
    assert statics[-1] == ["laser", "scanner_mount"], statics
print("rosbags:", n)
assert n == counts, (n, counts)
print("recording decodes identically with mcap-ros2-support and rosbags")
PYEOF
  # play into a fresh listener: the latched /map and /tf_static come from the bag
  bg "$BIMSCAN" bag play "$bag" --topics /map /tf_static /chatter /tf --linger 8 --wait-for-subscribers 20
  local p=$!; sleep 1
  timeout 60 "$DEMO" listener --ros-args -p expect:=10 -p timeout_s:=15 -p check_service:=false \
    -p check_action:=false; local r=$?
  wait $p; local rp=$?
  echo "listener rc=$r play rc=$rp"; [ $r = 0 ] && [ $rp = 0 ]
}
