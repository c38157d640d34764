#!/bin/bash
# Multi-process and Cyclone DDS interop checks. Must run INSIDE tests/netns.sh (it refuses
# otherwise). Binaries come from $BIMSCAN_BIN_DIR (default <repo>/target/debug).
# Prints PASS/FAIL per check and "N passed, M failed"; exit 1 when any check fails.
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
ifs=$(awk -F: 'NR>2 {gsub(/ /,"",$1); print $1}' /proc/net/dev | tr '\n' ' ')
if [ "$ifs" != "lo " ]; then
  echo "interop/run.sh: SAFETY: interfaces '$ifs' visible; run me through tests/netns.sh" >&2
  exit 99
fi
BIN=${BIMSCAN_BIN_DIR:-$ROOT/target/debug}
PY=${BIMSCAN_PYTHON:-$ROOT/.venv/bin/python}
DEMO=$BIN/runtime_demo
BIMSCAN=$BIN/bimscan
for f in "$DEMO" "$BIMSCAN" "$PY"; do
  [ -x "$f" ] || { echo "FAIL setup: $f missing (build first; python peers: tests/requirements.txt)"; exit 1; }
done
"$PY" -c "import cyclonedds, mcap_ros2, rosbags" 2>/dev/null \
  || { echo "FAIL setup: $PY lacks the pinned peers of tests/requirements.txt"; exit 1; }
export CYCLONEDDS_URI=file://$ROOT/tests/interop/cyclone_lo.xml
LOGS=${BIMSCAN_TEST_LOGS:-$ROOT/out/test-logs}
mkdir -p "$LOGS"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
PYDIR=$ROOT/tests/interop/py
pass=0; fail=0; domain=40
check() {
  local name=$1; shift
  # BIMSCAN_CHECKS=REGEX runs only the checks whose name matches (for iterating on one)
  if [ -n "${BIMSCAN_CHECKS:-}" ] && ! [[ $name =~ $BIMSCAN_CHECKS ]]; then return 0; fi
  domain=$((domain + 1))
  if ROS_DOMAIN_ID=$domain "$@" >"$LOGS/$name.log" 2>&1; then
    echo "PASS $name"; pass=$((pass + 1))
  else
    echo "FAIL $name (log: $LOGS/$name.log)"; tail -15 "$LOGS/$name.log" | sed 's/^/    /'; fail=$((fail + 1))
  fi
}
# Background processes are started in THIS shell so `wait` reaps them; every one is bounded.
# --foreground: GNU timeout otherwise signals the child AND its process group, so one
# kill -INT reaches the node twice and the runtime takes the second as "exit now" (130).
bg() { timeout --foreground 120 "$@" & }

# --- bimscan <-> bimscan, separate processes -------------------------------------------------
t_rust_pair() {  # topics (latched late joiner), TF, service, action; $1 = service mapping
  BIMSCAN_SERVICE_MAPPING=$1 bg "$DEMO" talker --ros-args -p count:=60 -p period_ms:=100 -p linger_s:=0
  local t=$!; sleep 2
  BIMSCAN_SERVICE_MAPPING=$1 timeout 60 "$DEMO" listener --ros-args -p expect:=3 -p timeout_s:=15
  local r=$?; kill -INT $t; wait $t; local rt=$?
  echo "listener rc=$r talker rc=$rt"; [ $r = 0 ] && [ $rt = 0 ]
}
t_params() {  # parameters from a ROS 2 YAML file and --ros-args, wildcard and node blocks
  cat >"$WORK/p.yaml" <<'YAML'
/**:
  ros__parameters:
    use_sim_time: false
    frame_id: odom
/robot/demo_params:
  ros__parameters:
    resolution: 0.1
    names: [a, b]
    robot:
      radius: 0.3
YAML
  out=$(timeout 30 "$DEMO" params --ros-args -r __ns:=/robot --params-file "$WORK/p.yaml" \
        -p enabled:=true -p resolution:=0.25 -r chatter:=/other/chatter) || return 1
  echo "$out"
  for want in node=/robot/demo_params resolution=0.25 frame_id=odom names=a,b robot.radius=0.3 \
              enabled=true "remapped chatter=/other/chatter"; do
    grep -qx "$want" <<<"$out" || { echo "missing: $want"; return 1; }
  done
  # unknown names and absurd values are refused, naming them
  e=$(timeout 30 "$DEMO" params --ros-args -p resolutoin:=0.1 2>&1) && return 1
  grep -q "resolutoin" <<<"$e" || { echo "unknown name not reported: $e"; return 1; }
  e=$(timeout 30 "$DEMO" params --ros-args -p resolution:=50.0 2>&1) && return 1
  grep -q "resolution.*must be in" <<<"$e" || { echo "absurd value not refused: $e"; return 1; }
  echo "unknown and absurd parameters refused"
}

# --- bimscan <-> Cyclone DDS ----------------------------------------------------------------
t_rust_to_cyclone() {  # late joiner: /map, /tf_static, LaserScan, PointCloud2 tile
  bg "$DEMO" talker --ros-args -p count:=100 -p period_ms:=100 -p linger_s:=0
  local t=$!; sleep 3
  (cd "$PYDIR" && timeout 60 "$PY" listener.py 20); local r=$?
  kill -INT $t; wait $t; [ $r = 0 ]
}
t_cyclone_scan_to_rust() {
  (cd "$PYDIR" && exec timeout 60 "$PY" scan_talker.py 100 0.1) & local t=$!
  timeout 60 "$DEMO" scan-listener --ros-args -p expect:=5 -p timeout_s:=20; local r=$?
  wait $t; [ $r = 0 ]
}
t_cyclone_client_rust_service() {  # the rmw_cyclonedds request header, Cyclone mapping
  BIMSCAN_SERVICE_MAPPING=cyclone bg "$DEMO" talker --ros-args -p count:=300 -p period_ms:=100 -p linger_s:=0
  local t=$!; sleep 1
  (cd "$PYDIR" && timeout 60 "$PY" getmap_client.py get_map 3 20); local r=$?
  kill -INT $t; wait $t; [ $r = 0 ]
}
t_wrong_mapping_fails() {  # documented negative: Enhanced server, rmw_cyclonedds client
  BIMSCAN_SERVICE_MAPPING=enhanced bg "$DEMO" talker --ros-args -p count:=300 -p period_ms:=100 -p linger_s:=0
  local t=$!; sleep 1
  (cd "$PYDIR" && timeout 60 "$PY" getmap_client.py get_map 2 20 --expect-fail); local r=$?
  kill -INT $t; wait $t; [ $r = 0 ]
}

check rust_pair_enhanced t_rust_pair enhanced
check rust_pair_cyclone_mapping t_rust_pair cyclone
check params_yaml_and_ros_args t_params
check interop_rust_to_cyclone_late_joiner t_rust_to_cyclone
check interop_cyclone_scan_to_rust t_cyclone_scan_to_rust
check interop_cyclone_client_rust_service t_cyclone_client_rust_service
check interop_wrong_mapping_fails_as_documented t_wrong_mapping_fails
for extra in "$ROOT"/tests/interop/checks/*.sh; do
  [ -e "$extra" ] || continue
  # each file defines t_<name> functions and lists them in CHECKS
  CHECKS=(); . "$extra"
  for c in "${CHECKS[@]}"; do check "${c#t_}" "$c"; done
done
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
