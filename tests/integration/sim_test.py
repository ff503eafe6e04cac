#!/usr/bin/env python3
"""camnav sim end to end: renders a small scenario, checks the output layout and ground truth,
that the same seed gives byte-identical files whatever the thread count, that another seed does
not, and that a broken scenario is refused naming the JSON path."""
import filecmp, json, math, os, shutil, subprocess, sys, tempfile
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402

CAMNAV, SRC = sys.argv[1], sys.argv[2]
SCENARIO = os.path.join(SRC, "tests", "sim", "tiny.scenario.json")
check = Checks()

def sim(out, *extra):
    return subprocess.run([CAMNAV, "sim", "--scenario", SCENARIO, "--out", out, *extra],
                          capture_output=True, text=True, timeout=600)

def tree(d):
    files = []
    for root, _, names in os.walk(d):
        for n in names:
            files.append(os.path.relpath(os.path.join(root, n), d))
    return sorted(files)

tmp = tempfile.mkdtemp()
try:
    a, b, c = (os.path.join(tmp, x) for x in "abc")
    r = sim(a, "--jobs", "1")
    check(r.returncode == 0, "sim exits 0 (stderr: %s)" % r.stderr[-500:])
    manifest = json.load(open(os.path.join(a, "manifest.json")))
    check(manifest["format"] == "camnav.sim/1", "manifest format")
    check(set(manifest["cameras"]) == {"cam-lobby", "cam-corridor-west", "cam-corridor-east"},
          "footage for every camera")
    for cam in manifest["cameras"].values():
        first = os.path.join(a, cam["frames"] % 0)
        check(os.path.isfile(first), "camera frame " + first)
    seqs = {s["id"]: s for s in manifest["sequences"]}
    check(seqs["short-walk"]["count"] == 5, "2 m at 1 m/s, 2 frames/s: 5 frames")
    # The output's building file points each camera at its footage and is valid.
    chk = subprocess.run([CAMNAV, "check", os.path.join(a, "building.json")], capture_output=True, text=True)
    check(chk.returncode == 0, "the rewritten building.json is valid: " + chk.stdout[-300:])
    bj = json.load(open(os.path.join(a, "building.json")))
    check(all(cam["source"].startswith("file:cameras/") for cam in bj["cameras"]), "sources rewritten")
    # Ground truth of the pose placed relative to the sign.
    line = json.loads(open(os.path.join(a, "truth", "sign-5m.jsonl")).readline())
    sign = next(p for p in bj["pois"] if p["id"] == "corridor-sign-west")
    dx = line["position"][0] - sign["position"][0]
    dy = line["position"][1] - sign["position"][1]
    check(abs(math.hypot(dx, dy) - 5.0) < 1e-6, "pose 5 m from the POI")
    angle = math.degrees(math.acos(-dx / math.hypot(dx, dy)))  # the sign faces -x
    check(abs(angle - 15.0) < 1e-6, "pose 15 deg off the POI's normal (%.3f)" % angle)
    check(any(v["id"] == "corridor-sign-west" and v["pixels"] > 100 for v in line["visible_pois"]),
          "the POI is recorded as visible")
    check(len(line["cam_from_floor"]["rotation"]) == 9, "full pose in the truth")
    check(os.path.isfile(os.path.join(a, line["file"])), "phone frame file exists")
    check(os.path.isfile(os.path.join(a, line["people_mask"])), "people mask exists")
    walk = [json.loads(l) for l in open(os.path.join(a, "truth", "short-walk.jsonl"))]
    check(walk[0]["area"] == "corridor" and abs(walk[-1]["distance_m"] - 2.0) < 1e-9, "walk truth")
    # Where the people seen in a frame stand: each once, by the label of the mask, on the floor
    # plan, in front of the phone (their middle, in the camera's axes).
    check(all("people" in l for l in walk + [line]), "every truth line lists the people seen")
    seen_people = [p for l in walk + [line] for p in l.get("people", [])]
    for l in walk + [line]:
        labels = [p["label"] for p in l.get("people", [])]
        check(len(labels) == len(set(labels)) and all(1 <= k <= 2 for k in labels),
              "frame %d: people by their mask labels %s" % (l["frame"], labels))
        for p in l.get("people", []):
            r = l["cam_from_floor"]["rotation"]
            tr = l["cam_from_floor"]["translation"]
            x = [p["position"][0], p["position"][1], p["height_m"] / 2]
            z = sum(r[6 + k] * x[k] for k in range(3)) + tr[2]
            check(z > 0 and 1.5 <= p["height_m"] <= 1.95 and
                  abs(math.hypot(*p["direction"]) - 1) < 1e-9,
                  "frame %d: person %d stands in front of the phone (%.2f m)" % (l["frame"], p["label"], z))
    print("people seen in the truth lines: %d" % len(seen_people))
    # The phone's sensors: gravity in the camera's axes, and an attitude whose change from frame
    # to frame is the camera's true rotation (within its noise, 0.1 degrees per axis, and lag).
    sensors = [json.loads(l) for l in open(os.path.join(a, seqs["short-walk"]["sensors"]))]
    check(len(sensors) == len(walk) and all(len(x["gravity"]) == 3 and len(x["attitude"]) == 4 for x in sensors),
          "gravity and attitude with every frame")

    def rotation_of(q):  # [w, x, y, z] -> 3x3
        w, x, y, z = q
        return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]

    def mul(p, q):
        return [[sum(p[i][k] * q[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    def transpose(p):
        return [list(r) for r in zip(*p)]

    def angle_deg(p):
        return math.degrees(math.acos(max(-1.0, min(1.0, (p[0][0] + p[1][1] + p[2][2] - 1) / 2))))

    worst = 0.0
    for i in range(1, len(walk)):
        def cam_from_floor(k):
            return [[walk[k]["cam_from_floor"]["rotation"][3 * r + c] for c in range(3)] for r in range(3)]
        true_turn = mul(cam_from_floor(i), transpose(cam_from_floor(i - 1)))  # cam_now_from_cam_before
        measured = mul(transpose(rotation_of(sensors[i]["attitude"])), rotation_of(sensors[i - 1]["attitude"]))
        worst = max(worst, angle_deg(mul(measured, transpose(true_turn))))
    check(worst < 1.0, "the attitude's change is the camera's rotation (worst %.2f degrees)" % worst)
    # The pedometer: a count that never goes back, about a step each 0.67 m walked (2 m here:
    # 3 steps, a miss or a false one either way, the last perhaps not yet counted).
    steps = [x["steps"] for x in sensors]
    check(all(b >= a for a, b in zip(steps, steps[1:])), "the step count never goes back")
    check(1 <= steps[-1] <= 4, "about a step each 0.67 m walked (%d over 2 m)" % steps[-1])
    check(all("steps" not in json.loads(l) for l in open(os.path.join(a, seqs["sign-5m"]["sensors"]))),
          "no steps with a single pose")
    # Determinism: same seed, other thread count -> identical bytes; other seed -> different.
    r = sim(b, "--jobs", "2")
    check(r.returncode == 0, "second run exits 0")
    same = tree(a) == tree(b) and all(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False)
                                      for f in tree(a) if f != "manifest.json")
    check(same, "same seed: byte-identical output with 1 and 2 threads")
    r = sim(c, "--seed", "4", "--jobs", "2")
    check(r.returncode == 0, "third run exits 0")
    check(not filecmp.cmp(os.path.join(a, "phone/sign-5m/00000.jpg"),
                          os.path.join(c, "phone/sign-5m/00000.jpg"), shallow=False),
          "another seed gives another frame")
    # A broken scenario: exit 2, the JSON path named.
    bad = json.load(open(SCENARIO))
    bad["building"] = os.path.join(SRC, "floorplans", "demo", "building.json")
    bad["phone"]["intrinsics"]["fx"] = -1
    bad["walks"][0]["waypoints"] = [[1, 1]]
    bad["phone"]["attitude_lag_s"] = 0.5  # the simulated attitude's limits: lag up to 0.2 s
    bad["phone"]["attitude_drift_deg_s"] = -1
    bad["phone"]["step_miss_share"] = 0.9  # the pedometer misses at most half the steps
    bad_path = os.path.join(tmp, "bad.scenario.json")
    json.dump(bad, open(bad_path, "w"))
    r = subprocess.run([CAMNAV, "sim", "--scenario", bad_path, "--out", os.path.join(tmp, "d")],
                       capture_output=True, text=True)
    check(r.returncode == 2, "bad scenario: exit 2")
    check("/phone/intrinsics/fx" in r.stderr and "/walks/0/waypoints" in r.stderr and
          "/phone/attitude_lag_s" in r.stderr and "/phone/attitude_drift_deg_s" in r.stderr and
          "/phone/step_miss_share" in r.stderr,
          "bad scenario: every problem named by path: " + r.stderr[-400:])
    # A walk that first looks at a POI the building does not have.
    bad = json.load(open(SCENARIO))
    bad["building"] = os.path.join(SRC, "floorplans", "demo", "building.json")
    bad["walks"][0]["look_at"] = "no-such-sign"
    json.dump(bad, open(bad_path, "w"))
    r = subprocess.run([CAMNAV, "sim", "--scenario", bad_path, "--out", os.path.join(tmp, "d")],
                       capture_output=True, text=True)
    check(r.returncode == 2 and 'look_at: unknown POI "no-such-sign"' in r.stderr,
          "unknown look_at POI: exit 2, named: " + r.stderr[-300:])
finally:
    shutil.rmtree(tmp)

check.finish()
