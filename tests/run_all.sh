#!/bin/bash
# THE test command of bimscan (README; .ci/run calls it):
#   1. creates/refreshes .venv with the pinned Python peers of tests/requirements.txt
#   2. cargo build --workspace --all-targets            (outside the namespace: may fetch crates)
#   3. cargo test --workspace --offline                 (INSIDE a private loopback-only netns)
#   4. multi-process + Cyclone DDS interop checks       (INSIDE the same kind of netns)
# Fails when any step or test fails. Refuses to run DDS tests without a private namespace.
set -u -o pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
export BIMSCAN_BIN_DIR=$CARGO_TARGET_DIR/debug
PY=${BIMSCAN_PYTHON:-$ROOT/.venv/bin/python}
export BIMSCAN_PYTHON=$PY
step() { echo; echo "=== $* ($(date -u +%H:%M:%S))"; }
failed=()

step "1/4 Python test peers (.venv, tests/requirements.txt)"
if [ ! -x "$PY" ]; then
  python3 -m venv "$ROOT/.venv" || { echo "cannot create .venv"; exit 1; }
fi
if ! "$PY" - "$ROOT/tests/requirements.txt" <<'PYEOF'
import sys
from importlib.metadata import version, PackageNotFoundError
missing = []
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if not line:
        continue
    name, want = line.split("==")
    try:
        if version(name) != want:
            missing.append(line)
    except PackageNotFoundError:
        missing.append(line)
sys.exit(1 if missing else 0)
PYEOF
then
  "$PY" -m pip install --quiet -r "$ROOT/tests/requirements.txt" || { echo "pip install failed"; exit 1; }
fi
peers=$("$PY" -c "import cyclonedds, mcap, mcap_ros2, rosbags, ifcopenshell; from importlib.metadata import version as v; print(*(n + ' ' + v(n) for n in ('cyclonedds', 'mcap', 'mcap-ros2-support', 'rosbags', 'ifcopenshell')))") \
  || { echo "pinned peers not importable"; exit 1; }
echo "peers: $peers"

step "2/4 cargo build --workspace --all-targets"
cargo build --workspace --all-targets || { echo "BUILD FAILED"; exit 1; }

step "3/4 cargo test --workspace --offline (inside a private loopback-only network namespace)"
tests/netns.sh cargo test --workspace --offline --no-fail-fast || failed+=("cargo test")

step "4/4 multi-process and Cyclone DDS interop checks (inside a private network namespace)"
tests/netns.sh tests/interop/run.sh || failed+=("interop")

echo
if [ ${#failed[@]} -eq 0 ]; then
  echo "ALL TESTS PASSED"
else
  echo "FAILED: ${failed[*]}"
  exit 1
fi
