#!/usr/bin/env python3
"""camnav relpose on the real Strecha Herz-Jesu-P8 photos against their LIDAR ground truth:
every pair whose cameras are rotated >= 15 deg apart. Prints a table; fails when a pair's
rotation error exceeds --max-rot-deg or its translation direction error --max-dir-deg.
Exits 77 (skipped) when the data set is not beside the project."""
import argparse, json, math, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("camnav")
ap.add_argument("data")
ap.add_argument("--max-rot-deg", type=float, default=0.5)
ap.add_argument("--max-dir-deg", type=float, default=1.5)
ap.add_argument("--min-angle-deg", type=float, default=15.0)
ap.add_argument("--max-angle-deg", type=float, default=180.0)
ap.add_argument("--features", default="brisk")
ap.add_argument("--extra", default="", help="more relpose options")
args = ap.parse_args()

cams_file = os.path.join(args.data, "cameras.json")
if not os.path.isfile(cams_file):
    print("skipped: no data set at " + args.data)
    sys.exit(77)
cams = json.load(open(cams_file))["cameras"]

def mat(r): return [r[0:3], r[3:6], r[6:9]]
def mul(a, b): return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def tr(a): return [[a[j][i] for j in range(3)] for i in range(3)]
def mv(a, v): return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]
def angle(r):
    # atan2, not acos: the ground truth's rotations have a few digits, and near 0 their cosine can
    # pass 1 (acos would read 0) or lose small angles.
    s = math.sqrt((r[2][1] - r[1][2]) ** 2 + (r[0][2] - r[2][0]) ** 2 + (r[1][0] - r[0][1]) ** 2) / 2
    return math.degrees(math.atan2(s, (r[0][0] + r[1][1] + r[2][2] - 1) / 2))
def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]

tmp = tempfile.mkdtemp()
kfiles = {}
for cid, c in cams.items():
    kfiles[cid] = os.path.join(tmp, cid + ".json")
    json.dump(c["intrinsics"], open(kfiles[cid], "w"))

rows, failures = [], 0
ids = sorted(cams)
for i, a in enumerate(ids):
    for b in ids[i + 1:]:
        ra, rb = mat(cams[a]["cam_from_world_R"]), mat(cams[b]["cam_from_world_R"])
        r_gt = mul(rb, tr(ra))
        if angle(r_gt) < args.min_angle_deg or angle(r_gt) > args.max_angle_deg:
            continue
        ca, cb = cams[a]["center_in_world"], cams[b]["center_in_world"]
        t_gt = unit(mv(rb, [ca[k] - cb[k] for k in range(3)]))
        out = subprocess.run([args.camnav, "relpose", "--json", "--features", args.features, *args.extra.split(),
                              "--image1", os.path.join(args.data, cams[a]["image"]), "--intrinsics1", kfiles[a],
                              "--image2", os.path.join(args.data, cams[b]["image"]), "--intrinsics2", kfiles[b]],
                             capture_output=True, text=True)
        try:
            res = json.loads(out.stdout)
        except ValueError:
            res = {"ok": False, "error": {"message": out.stderr.strip()}}
        if not res.get("ok"):
            rows.append((a, b, angle(r_gt), None, None, 0, 0, res["error"]["message"]))
            failures += 1
            continue
        r_est = mat(res["R_2_from_1"])
        rot_err = angle(mul(r_est, tr(r_gt)))
        t_est = unit(res["t_2_from_1"])
        cross = [t_est[1] * t_gt[2] - t_est[2] * t_gt[1], t_est[2] * t_gt[0] - t_est[0] * t_gt[2],
                 t_est[0] * t_gt[1] - t_est[1] * t_gt[0]]
        dir_err = math.degrees(math.atan2(math.sqrt(sum(x * x for x in cross)), sum(x * y for x, y in zip(t_est, t_gt))))
        ok = rot_err <= args.max_rot_deg and dir_err <= args.max_dir_deg
        failures += 0 if ok else 1
        rows.append((a, b, angle(r_gt), rot_err, dir_err, res["inliers"], res["matches"], "" if ok else "over the limit"))

print("pair       rotation  rot.err  dir.err  inliers/matches")
for a, b, ang, re_, de, inl, m, note in rows:
    if re_ is None:
        print("%s-%s  %6.1f°   failed: %s" % (a, b, ang, note))
    else:
        print("%s-%s  %6.1f°  %6.3f°  %6.3f°  %5d/%d %s" % (a, b, ang, re_, de, inl, m, note))
good = [r for r in rows if r[3] is not None]
if good:
    print("max rotation error %.3f°, max direction error %.3f° over %d pairs" %
          (max(r[3] for r in good), max(r[4] for r in good), len(good)))
print("%d passed, %d failed" % (len(rows) - failures, failures))
sys.exit(1 if failures else 0)
