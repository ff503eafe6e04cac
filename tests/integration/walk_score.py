#!/usr/bin/env python3
"""Scores one navigation session (camnav replay's JSON lines) of a rendered walk against its
ground truth, as iSAT measures navigation:
  arrived      the session said "arrived" on a frame where the phone truly was within 2 m of
               the destination (frames it said so while truly more than 3 m away are counted:
               false arrivals);
  error        position error over every frame the session placed (tracking or arrived);
  drift        on the frames placed by the odometry alone, the error gained since the last fix
               over the distance walked since it (in percent; stretches of 1 m or more);
  checkpoints  at each turn of the route from the walk's start (the first frame within 3 m
               of the turn's landmark), the instruction shown is that turn's.
  walk_score.py RENDER_DIR WALK_ID TRACK.jsonl BUILDING.json [--json]"""
import json, math, os, sys


def percentile(v, p):
    if not v:
        return None
    v = sorted(v)
    return v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]


def score(render, walk, track, building, route=None):
    """`route`: the reference route's instructions from the walk's true start (camnav route
    --json), for the turn checkpoints; None skips them."""
    manifest = json.load(open(os.path.join(render, "manifest.json")))
    seq = [s for s in manifest["sequences"] if s["id"] == walk][0]
    truth = [json.loads(l) for l in open(os.path.join(render, seq["truth"])) if l.strip()]
    lines = [json.loads(l) for l in open(track) if l.strip()]
    n = min(len(truth), len(lines))
    landmarks = {l["id"]: l for l in building["landmarks"]}
    # The destination as the session resolved it: the landmark of the last instruction.
    dest = None
    for l in lines:
        if l.get("instruction") and l["instruction"].get("landmark"):
            dest = l["instruction"]["landmark"]
    dest_xy = landmarks[dest]["position"] if dest in landmarks else None

    errors, drift, arrived_ok, arrived_wrong, first_arrival = [], [], False, 0, None
    last_fix = None  # (truth distance, error) at the last fixed frame
    for i in range(n):
        u, t = lines[i], truth[i]
        true_xy = t["position"][:2]
        if u["position"] is not None and u["state"] in ("tracking", "arrived"):
            e = math.dist(u["position"], true_xy)
            errors.append(e)
            if u.get("source") == "fix":
                last_fix = (t["distance_m"], e)
            elif u.get("source") in ("vo", "relocalized") and last_fix:
                walked = t["distance_m"] - last_fix[0]
                if walked >= 1.0:
                    drift.append(100.0 * max(0.0, e - last_fix[1]) / walked)
        if u["state"] == "arrived" and dest_xy is not None:
            d = math.dist(true_xy, dest_xy)
            if d <= 2.0 and first_arrival is None:
                first_arrival = i
                arrived_ok = True
            if d > 3.0:
                arrived_wrong += 1
    checkpoints = []
    if route:
        for ins in route["instructions"]:
            if ins["action"] in ("straight", "arrive"):
                continue
            at = landmarks[ins["at"]]["position"]
            frame = next((i for i in range(n) if math.dist(truth[i]["position"][:2], at) <= 3.0), None)
            if frame is None:
                continue
            shown = lines[frame].get("instruction") or {}
            checkpoints.append({"landmark": ins["at"], "expected": ins["action"], "frame": frame,
                                "shown": shown.get("action"), "shown_at": shown.get("landmark"),
                                "right": shown.get("action") == ins["action"] and shown.get("landmark") == ins["at"]})
    length = truth[n - 1]["distance_m"] if n else 0.0
    return {"walk": walk, "frames": n, "length_m": round(length, 1), "placed": len(errors),
            "arrived": arrived_ok, "arrived_at": first_arrival, "arrived_while_far": arrived_wrong,
            "error_median_m": percentile(errors, 0.5), "error_p95_m": percentile(errors, 0.95),
            "errors": errors, "drift_pct_median": percentile(drift, 0.5), "drift_pct_p95": percentile(drift, 0.95),
            "drift": drift, "checkpoints": checkpoints}


if __name__ == "__main__":
    render, walk, track, building_path = sys.argv[1:5]
    result = score(render, walk, track, json.load(open(building_path)))
    print(json.dumps({k: v for k, v in result.items() if k not in ("errors", "drift")}))
