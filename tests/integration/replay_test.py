#!/usr/bin/env python3
"""camnav replay end to end: a short rendered walk along the demo building's corridor towards a
sign a camera sees, replayed through the session code with the cameras' footage. Fails when a
line misses a field of docs/interfaces.md, when the walk is not located within 0.6 m (median 0.3 m), when the
user does not arrive, or when bad input is not refused with exit 2 and a message naming it."""
import json, os, subprocess, sys, tempfile
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402

CAMNAV, SRC = sys.argv[1], sys.argv[2]
# The rendered walk: given (rendered once for several tests) or rendered here.
work = os.path.abspath(sys.argv[3]) if len(sys.argv) > 3 else tempfile.mkdtemp()
check = Checks()
SCENARIO = os.path.join(SRC, "tests", "sim", "smoke-walk.scenario.json")
SEQ = "corridor-to-kitchen"


def replay(*options, timeout=300):
    return subprocess.run([CAMNAV, "replay", "--building", os.path.join(work, "building.json"),
                           "--phone-video", os.path.join(work, "phone", SEQ, "%05d.jpg"),
                           "--phone-intrinsics", os.path.join(work, "phone", "intrinsics.json"),
                           *options], capture_output=True, text=True, timeout=timeout)


if not os.path.exists(os.path.join(work, "manifest.json")):
    r = subprocess.run([CAMNAV, "sim", "--scenario", SCENARIO, "--out", work],
                       capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, "sim renders the walk: " + r.stderr[-300:])
manifest = json.load(open(os.path.join(work, "manifest.json")))
seq = [s for s in manifest["sequences"] if s["id"] == SEQ][0]
truth = [json.loads(l) for l in open(os.path.join(work, seq["truth"]))]
sensors = os.path.join(work, seq["sensors"])
start = "%.6f" % seq["start_t"]

# Towards the corridor crossing c1 (a landmark id): the walk ends 1.7 m from it.
out = os.path.join(tempfile.mkdtemp(), "track.jsonl")
semantic_out = out + ".semantic.json"
r = replay("--sensors", sensors, "--camera-start", start, "--to", "c1", "--out", out,
           "--semantic-out", semantic_out)
check(r.returncode == 0, "replay exits 0: " + r.stderr[-400:])

# The same walk through camnav eval, which replays it with the same code and scores it: the
# semantic map's labels against the truth (each point's true surface point by ray casting from
# the phone's true pose). Measured on this walk: 230 points, 87 % right.
ev = subprocess.run([CAMNAV, "eval", "--scenario", SCENARIO, "--work", tempfile.mkdtemp(), "--json"],
                    capture_output=True, text=True, timeout=600)
check(ev.returncode == 0, "eval of the walk exits 0: " + ev.stderr[-400:])
scored = json.loads(ev.stdout)["walks"][0] if ev.returncode == 0 else {}
check(scored.get("semantic_points", 0) >= 50,
      "the semantic map has the odometry's points (%d)" % scored.get("semantic_points", 0))
check((scored.get("semantic_accuracy") or 0) >= 0.8,
      "semantic labels: %.1f %% right (at least 80 %%)" % (100 * (scored.get("semantic_accuracy") or 0)))
# Points on passers-by are counted from the rendering's people masks, which only a rendering
# with people has.
masked = any("people_mask" in l for l in truth)
check("semantic_points_on_people" in scored, "eval gives semantic_points_on_people")
on_people = scored.get("semantic_points_on_people")
check((on_people is None) != masked and (on_people is None or 0 <= on_people <= scored["semantic_points"]),
      "semantic points on people: %s (the rendering %s people masks)" %
      (on_people, "has" if masked else "has no"))
on_people_right = scored.get("semantic_accuracy_on_people")
check((on_people_right is None) == (not on_people) and
      (on_people_right is None or 0 <= on_people_right <= 1),
      "semantic accuracy on people: %s of %s points" % (on_people_right, on_people))
# The confusion counts every scored point once: true area -> label -> points.
confusion = scored.get("semantic_confusion", {})
counted = sum(n for row in confusion.values() for n in row.values())
right = sum(row.get(area, 0) for area, row in confusion.items())
check(counted == scored.get("semantic_points") and
      abs(right - (scored.get("semantic_accuracy") or 0) * counted) < 0.5,
      "semantic confusion: %d points, %d on the diagonal" % (counted, right))
check(scored.get("arrived") == 1 and scored.get("false_arrivals") == 0,
      "eval: arrived, never falsely")
# The fixes scored by their own positions: on this walk every fix is well within 2 m.
fix_attempts, fixes = scored.get("fix_attempts", 0), scored.get("fixes", 0)
check(fix_attempts >= fixes >= len(truth) // 2 and scored.get("false_fixes") == 0,
      "eval: %d fixes of %d attempts, %s false" % (fixes, fix_attempts, scored.get("false_fixes")))
semantic = json.load(open(semantic_out))
check("replay: semantic map %d points" % len(semantic["points"]) in r.stderr,
      "replay names the semantic map's size")
lines = [json.loads(l) for l in open(out)]
check(len(lines) == len(truth), "one line per phone frame (%d of %d)" % (len(lines), len(truth)))
for field in ("frame", "t", "state", "floor", "position", "heading_deg", "area", "remaining_m",
              "instruction", "route"):
    check(all(field in l for l in lines), "every line has " + field)
check([l["frame"] for l in lines] == list(range(len(lines))), "frames numbered from 0")
check(abs(lines[1]["t"] - truth[1]["t"]) < 1e-6, "t from the sensors file")
fixed = [(l, t) for l, t in zip(lines, truth) if l["fix"] and l["fix"]["ok"]]
check(len(fixed) >= len(lines) // 2, "at least half the frames fixed (%d)" % len(fixed))
errors = []
for l, t in fixed:
    e = ((l["position"][0] - t["position"][0]) ** 2 + (l["position"][1] - t["position"][1]) ** 2) ** 0.5
    errors.append(e)
    check(e < 0.6, "frame %d within 0.6 m (%.2f m)" % (l["frame"], e))
    fe = ((l["fix"]["position"][0] - t["position"][0]) ** 2 + (l["fix"]["position"][1] - t["position"][1]) ** 2) ** 0.5
    check(fe < 0.6 and -180 <= l["fix"]["heading_deg"] <= 360,
          "frame %d: the fix's own position within 0.6 m (%.2f m)" % (l["frame"], fe))
    check(l["state"] in ("tracking", "arrived"), "frame %d tracking" % l["frame"])
errors.sort()
check(errors and errors[len(errors) // 2] < 0.3, "median error under 0.3 m (%s)" % errors)
check(lines[0]["instruction"] is not None and lines[0]["instruction"]["text"].startswith("In "),
      "an instruction with its distance: %s" % lines[0]["instruction"])
check(lines[0]["route"] and lines[0]["route"][-1] == [14.0, 6.5], "the route ends at c1")
check(lines[-1]["state"] == "arrived", "arrived at the end (%s)" % lines[-1]["state"])
check(all(l["state"] != "locating" for l in lines[1:]), "located from the second frame on")
# Between the fixes the odometry places the frames, as well as the fixes do.
check(all(l["source"] in ("fix", "vo", "relocalized", "held") for l in lines if l["position"]),
      "every position says where it comes from")
tracked = [(l, t) for l, t in zip(lines, truth) if l["source"] == "vo"]
check(sum(l["tracked_points"] >= 15 for l, _ in tracked) >= 2,
      "frames placed by the odometry against its map (%s)" % [l["tracked_points"] for l, _ in tracked])
for l, t in tracked:
    e = ((l["position"][0] - t["position"][0]) ** 2 + (l["position"][1] - t["position"][1]) ** 2) ** 0.5
    check(e < 0.6, "odometry frame %d within 0.6 m (%.2f m, %d points)" % (l["frame"], e, l["tracked_points"]))
# The cameras each frame is located against: all of them unless the map placed the frame before
# (15 points or more), and all of them at least once a second (SessionOptions'
# locate_interval_s); between, only those that see a POI in view. Measured on this walk: 10 of
# its 16 frames tried one camera of 3.
n_cameras = len(json.load(open(os.path.join(work, "building.json")))["cameras"])
tried = [l["cameras_tried"] for l in lines]
check(all(0 <= c <= n_cameras for c in tried), "cameras_tried within 0..%d (%s)" % (n_cameras, tried))
check(tried[0] == n_cameras, "the first frame tries every camera (%d)" % tried[0])
for prev, l in zip(lines, lines[1:]):
    if prev["tracked_points"] < 15:
        check(l["cameras_tried"] == n_cameras,
              "frame %d, after one the map did not place, tries every camera (%d)" %
              (l["frame"], l["cameras_tried"]))
    if l["cameras_tried"] < n_cameras:
        # (no such frame before: -inf, so the check below fails with its message)
        last_all = max((o["t"] for o in lines[:l["frame"]] if o["cameras_tried"] == n_cameras),
                       default=float("-inf"))
        check(l["t"] - last_all < 1.0, "frame %d: every camera tried within the last second (at %.2f s)" %
              (l["frame"], last_all))
check(sum(c < n_cameras for c in tried) >= 3,
      "while the map tracks, only the cameras with a POI in view are tried (%s)" % tried)

# The sensors' steps and attitude withheld (--no-steps, --no-attitude): the same walk still
# replayed, a line per frame, and located.
withheld = out + ".withheld.jsonl"
r = replay("--sensors", sensors, "--camera-start", start, "--to", "c1", "--no-steps",
           "--no-attitude", "--out", withheld)
check(r.returncode == 0, "replay --no-steps --no-attitude exits 0: " + r.stderr[-300:])
lines_withheld = [json.loads(l) for l in open(withheld)] if r.returncode == 0 else []
check(len(lines_withheld) == len(truth) and all(l["source"] != "steps" for l in lines_withheld),
      "without the steps, a line per frame and none placed by steps")
check(lines_withheld and lines_withheld[-1]["state"] == "arrived",
      "arrived without the steps and the attitude")

# A camera video of the wrong size (the phone's own frames): said once, its frames skipped,
# and with no other camera nothing is located: the session says so, it does not guess.
r = replay("--camera-video", "cam-lobby=" + os.path.join(work, "phone", SEQ, "%05d.jpg"), "--out", out)
check(r.returncode == 0 and r.stderr.count("camera cam-lobby is 960x540") == 1 and "skipped" in r.stderr,
      "a camera video of the wrong size is named once and skipped: " + r.stderr[-300:])
skipped = [json.loads(l) for l in open(out)]
check(len(skipped) == len(truth) and all(l["state"] == "locating" and l["position"] is None for l in skipped),
      "without a usable camera every frame is locating, without a position")

# Bad input: exit 2 naming what is wrong.
r = replay("--to", "Kitchn")
check(r.returncode == 0, "a destination with a typo is found: " + r.stderr[-200:])
r = replay("--to", "Nowhere at all")
check(r.returncode == 2 and "UNKNOWN_DESTINATION" in r.stderr and "did you mean" in r.stderr,
      "unknown destination: exit 2 with suggestions: " + r.stderr[-200:])
bad = os.path.join(tempfile.mkdtemp(), "bad.jsonl")
open(bad, "w").write('{"frame": 0, "gravity": [0, 1]}\n')
r = replay("--sensors", bad)
check(r.returncode == 2 and "bad.jsonl:1" in r.stderr and "gravity" in r.stderr,
      "bad sensors line named: " + r.stderr[-200:])
open(bad, "w").write('{"frame": 0, "gravity": [0, 9.8, 0]}\n{"frame": 1, "attitude": [0.5, 0, 0, 0]}\n')
r = replay("--sensors", bad)
check(r.returncode == 2 and "bad.jsonl:2: attitude" in r.stderr and "unit quaternion" in r.stderr,
      "bad attitude named: " + r.stderr[-200:])
open(bad, "w").write('{"frame": 0, "steps": 3}\n{"frame": 1, "steps": -1}\n')
r = replay("--sensors", bad)
check(r.returncode == 2 and "bad.jsonl:2: steps" in r.stderr and "pedometer" in r.stderr,
      "bad step count named: " + r.stderr[-200:])
r = subprocess.run([CAMNAV, "replay", "--building", os.path.join(work, "building.json"),
                    "--phone-video", os.path.join(work, "nothing", "%05d.jpg"),
                    "--phone-intrinsics", os.path.join(work, "phone", "intrinsics.json")],
                   capture_output=True, text=True, timeout=60)
check(r.returncode == 2 and "--phone-video" in r.stderr, "missing video: exit 2: " + r.stderr[-200:])
r = replay("--camera-video", "no-such-cam=x.mp4")
check(r.returncode == 2 and "UNKNOWN_CAMERA" in r.stderr, "unknown camera: exit 2")
check.finish()
