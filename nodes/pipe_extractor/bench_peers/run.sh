#!/usr/bin/env bash
# Cylinder RANSAC side by side: bimscan (fit_cylinder) vs PCL 1.13 SACMODEL_CYLINDER on the same
# points and normals, one run. Usage: nodes/pipe_extractor/bench_peers/run.sh [N ...]
# (default 20000 200000). The cloud stages (voxel, SOR, normals) are compared by
# maps/bench_peers/run.sh. Needs libpcl-dev and g++ (apt-get install -y libpcl-dev g++).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
work="$(mktemp -d /tmp/bimscan_cyl_peers.XXXXXX)"
trap 'rm -rf "$work"' EXIT
inc=$(ls -d /usr/include/pcl-1.* | head -1)
g++ -O3 -std=c++17 "$here/pcl_cylinder.cpp" -o "$work/pcl_cylinder" -I"$inc" -I/usr/include/eigen3 \
  -lpcl_common -lpcl_io -lpcl_sample_consensus -lpcl_segmentation
sizes=("$@"); [ $# -eq 0 ] && sizes=(20000 200000)
args=(); for n in "${sizes[@]}"; do args+=(--points "$n"); done
(cd "$repo" && cargo bench -q -p bimscan-pipe-extractor --no-default-features --bench bench_cylinder -- --write-dir "$work" "${args[@]}")
for n in "${sizes[@]}"; do
  "$work/pcl_cylinder" "$work/cyl_$n.pcd" 10000
  "$work/pcl_cylinder" "$work/cyl_$n.pcd" 1000
done
