# pipe_extractor over DDS, sourced by tests/interop/run.sh (uses its variables and helpers).
# A generated cloud (three rack pipes, a riser joined by a 90° elbow, a floor) is written with
# numpy; the node runs in one process, extract_pipes_client calls ~/extract_pipes from another,
# and python checks the answer against the known geometry.
CHECKS=(t_pipes_service)

t_pipes_service() {
  local node=$BIN/pipe_extractor client=$BIN/extract_pipes_client
  for f in "$node" "$client"; do
    [ -x "$f" ] || { echo "missing $f (cargo build -p bimscan-pipe-extractor --bins)"; return 1; }
  done
  "$PY" - "$WORK/pipes_cloud.ply" "$WORK/pipes_truth.json" <<'PYEOF' || return 1
import sys, json, numpy as np
rng = np.random.default_rng(5)
out, truth = sys.argv[1], []
pts = []
def pipe(s, e, r, step=0.006):
    s, e = np.array(s, float), np.array(e, float)
    d = e - s; L = np.linalg.norm(d); a = d / L
    h = np.array([1.0, 0, 0]) if abs(a[0]) < 0.6 else np.array([0, 1.0, 0])
    e1 = np.cross(a, h); e1 /= np.linalg.norm(e1); e2 = np.cross(a, e1)
    n = int(L / step) * int(2 * np.pi * r / step)
    t = rng.uniform(0, L, n); th = rng.uniform(0, 2 * np.pi, n)
    rr = r + rng.normal(0, 0.001, n)
    pts.append(s + np.outer(t, a) + (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2)) * rr[:, None])
    truth.append({"start": s.tolist(), "end": e.tolist(), "radius": r})
for y, r in [(0.0, 0.05715), (0.22, 0.03015), (0.45, 0.08415)]:
    pipe([0.0, y, 2.5], [3.0, y, 2.5], r)
# an L: along x at z = 0.6, a 90 degree elbow (bend radius 3 r), then up along z
r, b, cx = 0.05715, 3 * 0.05715, 2.0
pipe([0.0, 1.5, 0.6], [cx - b, 1.5, 0.6], r)
pipe([cx, 1.5, 0.6 + b], [cx, 1.5, 2.0], r)
n = 6000; phi = rng.uniform(0, np.pi / 2, n); psi = rng.uniform(0, 2 * np.pi, n)
centre = np.array([cx - b, 1.5, 0.6 + b])
radial = np.stack([np.sin(phi), np.zeros(n), -np.cos(phi)], 1)
tube = radial * np.cos(psi)[:, None] + np.array([0, 1.0, 0]) * np.sin(psi)[:, None]
pts.append(centre + radial * b + tube * (r + rng.normal(0, 0.001, n))[:, None])
g = np.mgrid[-0.5:3.5:0.01, -0.5:2.5:0.01].reshape(2, -1).T
pts.append(np.c_[g + rng.uniform(-0.004, 0.004, g.shape), rng.normal(0, 0.001, len(g))])
p = np.concatenate(pts).astype("<f4")
with open(out, "wb") as f:
    f.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {len(p)}\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n".encode())
    f.write(p.tobytes())
json.dump({"pipes": truth, "elbow": [cx, 1.5, 0.6]}, open(sys.argv[2], "w"))
print(f"cloud: {len(p)} points, {len(truth)} pipes, 1 elbow")
PYEOF
  bg "$node" --ros-args -p output_dir:="$WORK/pipes_out"
  local n=$!
  timeout 55 "$client" --ros-args -p cloud:="$WORK/pipes_cloud.ply" -p timeout_s:=45.0 \
    -p output:="$WORK/pipes_answer.json"
  local rc=$?
  kill -INT $n; wait $n; local rn=$?
  echo "client rc=$rc node rc=$rn"
  [ $rc = 0 ] || { cat "$WORK/pipes_answer.json" 2>/dev/null; return 1; }
  "$PY" - "$WORK/pipes_answer.json" "$WORK/pipes_truth.json" <<'PYEOF'
import sys, json, os, numpy as np
ans, truth = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
print(ans["message"], "| stages:", ", ".join(f"{t['stage'].split(' ')[0]} {t['seconds']:.2f}s" for t in ans["timings"]))
def matches(p, t):
    ts, te = np.array(t["start"]), np.array(t["end"]); a = (te - ts) / np.linalg.norm(te - ts)
    ps, pe = np.array(p["start"]), np.array(p["end"]); d = (pe - ps) / np.linalg.norm(pe - ps)
    off = lambda q: np.linalg.norm((q - ts) - a * np.dot(q - ts, a))
    return abs(np.dot(a, d)) > np.cos(np.radians(5)) and off(ps) < 0.02 and off(pe) < 0.02 \
        and abs(p["radius"] - t["radius"]) < max(0.15 * t["radius"], 0.005)
bad = 0
for i, t in enumerate(truth["pipes"]):
    m = [p for p in ans["pipes"] if matches(p, t)]
    print(f"true pipe {i} r={1000 * t['radius']:.1f} mm: matched by {[p['id'] for p in m]}")
    bad += len(m) != 1
extra = [p["id"] for p in ans["pipes"] if not any(matches(p, t) for t in truth["pipes"])]
print("unmatched predictions:", extra); bad += len(extra) > 0
corner = np.array(truth["elbow"])
el = [e for e in ans["elbows"] if np.linalg.norm(np.array(e["corner"]) - corner) < 0.06 and abs(e["angle_deg"] - 90) < 10]
print("elbows:", [(e["id"], round(e["angle_deg"], 1)) for e in ans["elbows"]], "matching the truth:", len(el))
bad += len(el) != 1 or len(ans["elbows"]) != 1
ifc = ans["ifc_path"]
text = open(ifc).read() if ifc and os.path.isfile(ifc) else ""
ok_ifc = text.count("IFCPIPESEGMENT(") == len(ans["pipes"]) > 0 and text.count("IFCPIPEFITTING(") == len(ans["elbows"])
print("ifc:", ifc, "with one IfcPipeSegment per pipe and one IfcPipeFitting per elbow" if ok_ifc else "MISSING or wrong")
bad += not ok_ifc
print("PASS pipes over DDS" if bad == 0 else "FAIL pipes over DDS")
sys.exit(1 if bad else 0)
PYEOF
}
