# The bimscan graph of launch_configs/site.yaml under `bimscan launch`, driven from outside
# like another ROS 2 node would: plan, scan the first station, merge. Sourced by
# tests/interop/run.sh (uses its variables and helpers).
CHECKS=(t_site_graph_plan_scan_merge)

t_site_graph_plan_scan_merge() {
  rm -rf "$ROOT/out/site"
  (cd "$ROOT" && PATH="$BIN:$PATH" exec timeout --foreground 300 "$BIMSCAN" launch launch_configs/site.yaml --grace 5) \
    >"$WORK/site.out" 2>&1 &
  local l=$! fail=0 out
  # the planner plans as soon as the latched /map reaches it
  out=$(timeout 120 "$BIMSCAN" call /station_planner/plan_stations bimscan_msgs/srv/PlanStations "{}" --timeout 60) || fail=1
  echo "$out" | grep -E "^(success|message):"
  grep -q "^success: true" <<<"$out" || { echo "plan_stations failed"; fail=1; }
  local goal
  goal=$("$PY" -c '
import sys, yaml, json
plan = yaml.safe_load(sys.stdin.read())["plan"]
s = min(plan["stations"], key=lambda s: s["order"])
print(json.dumps({"station_id": s["id"], "pose": {"header": {"frame_id": "map"}, "pose": s["pose"]},
                  "resolution_divider": 32, "quality": 1}))' <<<"$out") || fail=1
  if [ $fail = 0 ]; then
    out=$(timeout 300 "$BIMSCAN" send-goal /scan_station bimscan_msgs/action/ScanStation "$goal") || fail=1
    echo "$out" | grep -E "^(status|success|message):"
    out=$(timeout 300 "$BIMSCAN" call /cloud_merger/merge std_srvs/srv/Trigger --timeout 60) || fail=1
    echo "$out"
    grep -q "^success: true" <<<"$out" && [ -s "$ROOT/out/site/merged/site.ply" ] || { echo "merge failed"; fail=1; }
  fi
  kill -INT $l; wait $l; local rl=$?
  tail -5 "$WORK/site.out"
  grep -q "map_builder ready" "$WORK/site.out" || { echo "map_builder did not come up"; fail=1; }
  echo "launcher rc=$rl"
  [ $fail = 0 ] && [ $rl = 0 ]
}
