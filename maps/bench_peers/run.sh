#!/usr/bin/env bash
# Side-by-side cloud-stage benchmark: bimscan vs PCL 1.13 vs Open3D 0.20 on the same clouds,
# in one run, then the output agreement (compare.py). Usage: maps/bench_peers/run.sh [N ...]
# (default 1000000 10000000). Installs its peers if missing: Debian libpcl-dev + g++ (apt),
# open3d==0.20.0 into the Python at $BIMSCAN_PYTHON (default: the repo's .venv).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
sizes=("$@")
[ $# -eq 0 ] && sizes=(1000000 10000000)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target-cloud}"
py="${BIMSCAN_PYTHON:-$repo/.venv/bin/python}"
work="$(mktemp -d /tmp/bimscan_peers.XXXXXX)"
trap 'rm -rf "$work"' EXIT

if ! pkg-config --exists pcl_segmentation-1.13 2>/dev/null && [ ! -d /usr/include/pcl-1.13 ]; then
  apt-get update >/dev/null && apt-get install -y --no-install-recommends libpcl-dev g++ >/dev/null
fi
if ! "$py" -c "import open3d, numpy" 2>/dev/null; then
  "$py" -m pip install -q open3d==0.20.0 numpy
fi
inc=$(ls -d /usr/include/pcl-1.* | head -1)
g++ -O3 -fopenmp -std=c++17 "$here/pcl_stages.cpp" -o "$work/pcl_stages" -I"$inc" -I/usr/include/eigen3 \
  -lpcl_common -lpcl_io -lpcl_filters -lpcl_features -lpcl_search -lpcl_kdtree -lpcl_segmentation

(cd "$repo" && cargo build --release -q -p bimscan-maps --bench cloud_stages)
bench=$(ls -t "$CARGO_TARGET_DIR"/release/deps/cloud_stages-* | grep -v '\.d$' | head -1)
for n in "${sizes[@]}"; do
  echo "{\"load_average\": \"$(cut -d' ' -f1-3 /proc/loadavg)\", \"n\": $n}"
  "$bench" "$n" --write-dir "$work" | sed 's/^{"n"/{"tool": "bimscan", "n"/'
  echo "{\"load_average\": \"$(cut -d' ' -f1-3 /proc/loadavg)\"}"
  "$work/pcl_stages" "$work/scene_$n.pcd" 2 "$work"
  echo "{\"load_average\": \"$(cut -d' ' -f1-3 /proc/loadavg)\"}"
  "$py" "$here/open3d_stages.py" "$work/scene_$n.ply" "$work"
  "$py" "$here/compare.py" "$work" "$n"
  rm -f "$work"/scene_"$n".* "$work"/*_*.u32 "$work"/*_*.i32 "$work"/*_*.f32
done
