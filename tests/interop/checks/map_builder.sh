# map_builder node checks, sourced by tests/interop/run.sh (uses its variables and helpers).
CHECKS=(t_map_builder_cyclone_late_joiner t_map_builder_build_map_service)

MB_MODEL=$ROOT/bim/models/demo_site.ifc

t_map_builder_cyclone_late_joiner() {  # /map latched for a Cyclone late joiner, GetMap as rmw_cyclonedds
  local r=0 res
  for res in 0.05 0.1; do
    "$BIMSCAN" map "$MB_MODEL" --resolution $res -o "$WORK/mb_cli_$res" >/dev/null || { echo "bimscan map failed"; return 1; }
    local yaml; yaml=$(ls "$WORK"/mb_cli_$res/*/map.yaml | head -1)
    BIMSCAN_SERVICE_MAPPING=cyclone bg "$BIN/map_builder" --ros-args -p model:="$MB_MODEL" -p resolution:=$res
    local m=$!; sleep 4   # published long before the subscriber exists
    # 0.05 m: 90 k cells, fragmented on the topic, too large for a RustDDS service reply
    local expect=""; [ $res = 0.05 ] && expect=empty
    (cd "$PYDIR" && timeout 60 "$PY" map_peer.py "$yaml" 20 map_server/map $expect) || r=1
    kill -INT $m; wait $m || { echo "map_builder exit $?"; r=1; }
  done
  return $r
}

t_map_builder_build_map_service() {  # ~/build_map rebuilds and republishes; bad requests keep the map
  bg "$BIN/map_builder" --ros-args -p model:="$MB_MODEL" -r __node:=mb
  local m=$!
  local out
  out=$(timeout 60 "$BIMSCAN" call /mb/build_map bimscan_msgs/srv/BuildMap "{doors: closed, resolution: 0.1}") \
    || { kill -INT $m; wait $m; return 1; }
  echo "$out" | grep -E "^(success|message|storey|elevation):"
  grep -q "^success: true" <<<"$out" || { echo "closed-door rebuild failed"; kill -INT $m; wait $m; return 1; }
  grep -q "resolution: 0.1$" <<<"$out" || { echo "map not at 0.1 m"; kill -INT $m; wait $m; return 1; }
  out=$(timeout 60 "$BIMSCAN" call /mb/build_map bimscan_msgs/srv/BuildMap "{storey: No Such Floor}")
  echo "$out" | grep -E "^(success|message):"
  grep -q "^success: false" <<<"$out" && grep -q "No Such Floor" <<<"$out" \
    || { echo "unknown storey not refused by name"; kill -INT $m; wait $m; return 1; }
  # the last good map (0.1 m) is still what /map_server/map serves
  out=$(timeout 60 "$BIMSCAN" call /map_server/map nav_msgs/srv/GetMap) || { kill -INT $m; wait $m; return 1; }
  grep -q "resolution: 0.1$" <<<"$out" || { echo "GetMap does not serve the rebuilt map"; kill -INT $m; wait $m; return 1; }
  kill -INT $m; wait $m
}
