# wall_extractor checks, sourced by tests/interop/run.sh (uses its variables and helpers).
CHECKS=(t_walls_service)

t_walls_service() {  # a second process calls ~/inspect_walls on a simulated room
  local d=$WORK/walls
  mkdir -p "$d"
  # known-answer rectangular room: cloud.ply (300 k points), design.ifc, truth.json
  timeout 60 "$BIN/wall_sim" rect 300000 "$d" || return 1
  local ids
  ids=$("$PY" -c "import json,sys; t=json.load(open(sys.argv[1])); print(','.join(i for i,n in zip(t['wall_ids'],t['wall_points']) if n > 20000))" "$d/truth.json") || return 1
  echo "visible walls: $ids"
  [ -n "$ids" ] || { echo "no visible wall in the simulated room"; return 1; }
  bg "$BIN/wall_extractor" --ros-args -p output_dir:="$d/out"
  local n=$!
  timeout 50 "$BIN/walls_call" --ros-args -p cloud:="$d/cloud.ply" -p bim:="$d/design.ifc" \
    -p expect_ids:="$ids" -p timeout_s:=40 -p parameters:="tolerance_mm=3"
  local r=$?
  # a bad request is answered with success=false naming the file, not a crash
  local e
  e=$(timeout 30 "$BIN/walls_call" --ros-args -p cloud:="$d/missing.ply" -p timeout_s:=20 2>&1)
  local rb=$?
  echo "$e" | tail -2
  kill -INT $n; wait $n; local rn=$?
  echo "walls_call rc=$r bad-request rc=$rb node rc=$rn"
  [ $r = 0 ] && [ $rb != 0 ] && grep -q "missing.ply" <<<"$e" && [ $rn = 0 ]
}
