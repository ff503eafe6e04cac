#!/usr/bin/env python3
"""Scores a semantic map (camnav replay --semantic-out) of a rendered walk against its ground
truth: each map point's true position is where the ray through the pixel it was made from, cast
from the phone's true pose at that moment, first meets the building (floor, ceiling, walls, POI
boards); its true label is the area there, on the side the camera saw it from. Prints the
accuracy (labels equal to the truth's, iSAT's measure) and the confusion by area.
  semantic_score.py RENDER_DIR WALK_ID SEMANTIC.json [--json]"""
import json, math, os, sys


def load(render, walk):
    manifest = json.load(open(os.path.join(render, "manifest.json")))
    seq = [s for s in manifest["sequences"] if s["id"] == walk][0]
    building = json.load(open(os.path.join(render, manifest["building"])))
    k = json.load(open(os.path.join(render, seq["intrinsics"])))
    truth = [json.loads(l) for l in open(os.path.join(render, seq["truth"])) if l.strip()]
    return building, k, truth


def point_in_polygon(p, poly):
    inside = False
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if x > p[0]:
                inside = not inside
    return inside


def area_at(building, floor, p):
    for a in building["areas"]:
        if a["floor"] == floor and point_in_polygon(p, a["polygon"]):
            return a["id"]
    return None


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def first_hit(building, floor_id, origin, d):
    """Distance along unit ray d from origin to the nearest surface of the floor, or None."""
    floor = [f for f in building["floors"] if f["id"] == floor_id][0]
    height = floor.get("height_m", 3.0)
    best = None

    def keep(t):
        nonlocal best
        if t > 0.02 and (best is None or t < best):
            best = t

    for z in (0.0, height):  # floor and ceiling
        if abs(d[2]) > 1e-12:
            keep((z - origin[2]) / d[2])
    for w in building["walls"]:
        if w["floor"] != floor_id:
            continue
        wh = w.get("height_m", height)
        line = w["polyline"]
        for i in range(len(line) - 1):
            p, q = line[i], line[i + 1]
            e = (q[0] - p[0], q[1] - p[1])
            den = d[0] * e[1] - d[1] * e[0]
            if abs(den) < 1e-12:
                continue
            ap = (p[0] - origin[0], p[1] - origin[1])
            t = (ap[0] * e[1] - ap[1] * e[0]) / den
            u = (ap[0] * d[1] - ap[1] * d[0]) / den
            z = origin[2] + t * d[2]
            if 0 <= u <= 1 and 0 <= z <= wh:
                keep(t)
    for poi in building.get("pois", []):
        plane = poi.get("plane")
        if poi["floor"] != floor_id or not plane:
            continue
        n, up, c = plane["normal"], plane["up"], poi["position"]
        den = dot(d, n)
        if abs(den) < 1e-12:
            continue
        t = dot(sub(c, origin), n) / den
        x = [origin[i] + t * d[i] for i in range(3)]
        right = cross(up, n)
        r = sub(x, c)
        if abs(dot(r, right)) <= plane["width_m"] / 2 and abs(dot(r, up)) <= plane["height_m"] / 2:
            keep(t)
    return best


def true_label(building, k, truth_line, pixel):
    R = truth_line["cam_from_floor"]["rotation"]
    t = truth_line["cam_from_floor"]["translation"]
    # camera centre and the pixel's ray in the floor frame (R^T applied)
    c = [-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2]), -(R[1] * t[0] + R[4] * t[1] + R[7] * t[2]),
         -(R[2] * t[0] + R[5] * t[1] + R[8] * t[2])]
    ray_cam = [(pixel[0] - k["cx"]) / k["fx"], (pixel[1] - k["cy"]) / k["fy"], 1.0]
    d = [R[0] * ray_cam[0] + R[3] * ray_cam[1] + R[6] * ray_cam[2],
         R[1] * ray_cam[0] + R[4] * ray_cam[1] + R[7] * ray_cam[2],
         R[2] * ray_cam[0] + R[5] * ray_cam[1] + R[8] * ray_cam[2]]
    norm = math.sqrt(dot(d, d))
    d = [x / norm for x in d]
    hit = first_hit(building, truth_line["floor"], c, d)
    if hit is None:
        return None, None
    at = [c[i] + (hit - 0.01) * d[i] for i in range(3)]  # 1 cm on the camera's side
    return area_at(building, truth_line["floor"], at[:2]), at


def score(render, walk, semantic):
    building, k, truth = load(render, walk)
    by_t = sorted((line["t"], line) for line in truth)
    confusion, right, total, distances = {}, 0, 0, []
    for p in semantic["points"]:
        line = min(by_t, key=lambda e: abs(e[0] - p["t"]))[1]
        want, at = true_label(building, k, line, p["pixel"])
        if at is None:
            continue
        total += 1
        right += want == p["area"]
        confusion.setdefault(str(want), {}).setdefault(str(p["area"]), 0)
        confusion[str(want)][str(p["area"])] += 1
        distances.append(math.dist(at, p["position"]))
    distances.sort()
    return {"walk": walk, "points": total, "accuracy": right / total if total else None,
            "position_error_median_m": distances[len(distances) // 2] if distances else None,
            "confusion": confusion}


if __name__ == "__main__":
    render, walk, path = sys.argv[1:4]
    result = score(render, walk, json.load(open(path)))
    if "--json" in sys.argv:
        print(json.dumps(result))
    else:
        print("%s: %d points, labels right %.1f %%, point position error median %.2f m" %
              (walk, result["points"], 100 * (result["accuracy"] or 0),
               result["position_error_median_m"] or 0))
        for want, got in sorted(result["confusion"].items()):
            print("  true %-14s -> %s" % (want, ", ".join("%s %d" % kv for kv in sorted(got.items()))))
