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
    bad_path = os.path.join(tmp, "bad.scenario.json")
    json.dump(bad, open(bad_path, "w"))
    r = subprocess.run([CAMNAV, "sim", "--scenario", bad_path, "--out", os.path.join(tmp, "d")],
                       capture_output=True, text=True)
    check(r.returncode == 2, "bad scenario: exit 2")
    check("/phone/intrinsics/fx" in r.stderr and "/walks/0/waypoints" in r.stderr,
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
