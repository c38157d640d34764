# scan_station (ScanStation action) and cloud_merger (~/merge) checks, sourced by
# tests/interop/run.sh (uses its variables and helpers).
CHECKS=(t_scan_station_action_and_merge)

t_scan_station_action_and_merge() {  # two stations over DDS, feedback, persisted clouds, merged site
  local model=$ROOT/bim/models/demo_site.ifc store=$WORK/sm_store site=$WORK/sm_site
  "$BIMSCAN" map "$model" -o "$WORK/sm_map" >/dev/null || return 1
  local yaml; yaml=$(ls "$WORK"/sm_map/*/map.yaml | head -1)
  "$BIMSCAN" plan "$yaml" -o "$WORK/sm_plan" >/dev/null || { echo "plan failed"; return 1; }
  bg "$BIN/scan_station" --ros-args -p scene_ifc:="$model" -p store_dir:="$store" -p time_scale:=0.0
  local s=$!
  bg "$BIN/cloud_merger" --ros-args -p store_dir:="$store" -p output_dir:="$site"
  local m=$!
  local goals; goals=$("$PY" - "$WORK/sm_plan/stations.json" <<'PYEOF'
import json, math, sys
st = sorted(json.load(open(sys.argv[1]))["stations"], key=lambda s: s["order"])[:2]
for s in st:
    q = {"z": math.sin(s["yaw"] / 2), "w": math.cos(s["yaw"] / 2)}
    print(json.dumps({"station_id": f"s{s['id']}" if str(s["id"])[0].isdigit() else str(s["id"]),
                      "pose": {"header": {"frame_id": "map"},
                               "pose": {"position": {"x": s["x"], "y": s["y"], "z": 0.0}, "orientation": q}},
                      "resolution_divider": 32, "quality": 1}))
PYEOF
) || return 1
  local n=0 fail=0 total=0
  while read -r g; do
    n=$((n + 1))
    local out; out=$(timeout 300 "$BIMSCAN" send-goal /scan_station bimscan_msgs/action/ScanStation "$g")
    local r=$?; echo "$out" | grep -v "^feedback" ; echo "$out" | grep "^feedback" | head -3
    [ $r = 0 ] || { echo "goal $n failed"; fail=1; break; }
    grep -q '"phase":2' <<<"$out" || { echo "no SCANNING feedback for goal $n"; fail=1; }
    local uri count
    uri=$(grep "^  uri:" <<<"$out" | sed 's/.*file:\/\///')
    count=$(grep "^  point_count:" <<<"$out" | awk '{print $2}')
    [ -s "$uri" ] || { echo "station file $uri missing"; fail=1; }
    [ "${count:-0}" -gt 1000 ] || { echo "station $n has ${count:-0} points"; fail=1; }
    total=$((total + ${count:-0}))
  done <<<"$goals"
  if [ $fail = 0 ]; then
    local out; out=$(timeout 300 "$BIMSCAN" call /cloud_merger/merge std_srvs/srv/Trigger) || fail=1
    echo "$out"
    grep -q "^success: true" <<<"$out" || fail=1
    grep -q "2 stations, $total points" <<<"$out" || { echo "merged count is not the sum $total"; fail=1; }
    [ -s "$site/site.ply" ] && [ -s "$site/merge.json" ] || { echo "site files missing"; fail=1; }
  fi
  kill -INT $s $m; wait $s; local rs=$?; wait $m; local rm=$?
  echo "scan_station rc=$rs cloud_merger rc=$rm"
  [ $fail = 0 ] && [ $rs = 0 ] && [ $rm = 0 ]
}
