#!/usr/bin/env python3
"""camnav eval end to end on a small rendered scenario: three frames showing a POI a camera
sees and one showing a look-alike sign that no camera sees. Fails when a frame with a POI gets
no fix or a fix more than 0.5 m off, or when the look-alike gets any fix."""
import fcntl, json, os, shutil, subprocess, sys, tempfile
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402

CAMNAV, SRC = sys.argv[1], sys.argv[2]
work = tempfile.mkdtemp()
check = Checks()
SCENARIO = os.path.join(SRC, "tests", "sim", "smoke-eval.scenario.json")


def run_eval(*options, timeout=300):
    """camnav eval on the smoke scenario, rendered once into `work`."""
    return subprocess.run([CAMNAV, "eval", "--work", work, *options, "--scenario", SCENARIO],
                          capture_output=True, text=True, timeout=timeout)


try:
    r = run_eval("--json", "--method", "auto", "--method", "isat", timeout=900)
    check(r.returncode == 0, "eval exits 0: " + r.stderr[-400:])
    report = json.loads(r.stdout)
    isat_fixes = 0
    for case in report["cases"]:
        name = case["method"] + " " + case["sequence"]
        if case["method"] == "isat":
            # The paper's chain: fewer fixes, looser, but never a wrong one.
            if case["fixed"]:
                isat_fixes += case["eligible"]
                check(case["eligible"], name + ": no fix without a camera's POI in view")
                check(case["error_m"] < 1.0, name + ": error %.3f m < 1 m" % case["error_m"])
                check(abs(case["scale_error"]) < 0.1, name + ": scale error %.3f" % case["scale_error"])
            continue
        if case["eligible"]:
            check(case["fixed"], name + ": fixed (failure: %s)" % case["failure"])
            if case["fixed"]:
                check(case["error_m"] < 0.3, name + ": error %.3f m < 0.3 m" % case["error_m"])
                check(case["heading_error_deg"] < 3.0, name + ": heading error %.2f deg" % case["heading_error_deg"])
        else:
            check(not case["fixed"], name + ": no fix without a camera's POI in view")
    check(isat_fixes >= 1, "isat fixes at least one frame (%d)" % isat_fixes)
    check(report["total"]["auto"]["false_fixes"] == 0, "no false fixes")
    check(report["total"]["isat"]["false_fixes"] == 0, "no false isat fixes")
    check(len(report["cases"]) == 8, "four cases scored by two methods")
    # The table form works too and reuses the cached rendering.
    r = run_eval()
    check(r.returncode == 0 and "TOTAL auto" in r.stdout, "table output")
    check("rendering" not in r.stderr, "second run reuses the rendering")
    # A rendering made by an older sensor model (its manifest without "sensors"): only its sensor
    # readings are written again, the same bytes for the same model; its frames are kept.
    folder = os.path.join(work, [d for d in os.listdir(work) if os.path.isdir(os.path.join(work, d))][0])
    manifest_path = os.path.join(folder, "manifest.json")
    manifest = json.load(open(manifest_path))
    sensor_files = [os.path.join(folder, q["sensors"]) for q in manifest["sequences"]]
    sensors_before = [open(f, "rb").read() for f in sensor_files]
    frame = os.path.join(folder, manifest["sequences"][0]["frames"] % 0)
    frame_mtime = os.stat(frame).st_mtime_ns
    version = manifest.pop("sensors")
    json.dump(manifest, open(manifest_path, "w"))
    for f in sensor_files:
        open(f, "w").write("")
    r = run_eval()
    check(r.returncode == 0 and "writing the sensor readings" in r.stderr and "rendering" not in r.stderr,
          "an older sensor model: only the readings written again: " + r.stderr[-300:])
    check([open(f, "rb").read() for f in sensor_files] == sensors_before, "the same readings as rendered")
    check(os.stat(frame).st_mtime_ns == frame_mtime, "the frames kept")
    check(json.load(open(manifest_path))["sensors"] == version, "the manifest at the sensor model's version")
    # Another eval holding the rendering (its tracks half written): refused at once, exit 3.
    folders = [d for d in os.listdir(work) if os.path.isdir(os.path.join(work, d))]
    check(len(folders) == 1, "one rendering folder: %s" % folders)
    with open(os.path.join(work, folders[0], ".eval.lock"), "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        r = run_eval("--json", timeout=60)
        check(r.returncode == 3 and "in use by another camnav eval" in r.stderr,
              "a rendering in use: exit 3 (%d: %s)" % (r.returncode, r.stderr[-300:]))
        check(r.stdout == "", "nothing printed on stdout when refused")
    # A --work that is a file, not a folder: bad input, named.
    not_a_folder = os.path.join(work, "not-a-folder")
    open(not_a_folder, "w").close()
    r = subprocess.run([CAMNAV, "eval", "--work", not_a_folder, "--scenario", SCENARIO],
                       capture_output=True, text=True, timeout=60)
    check(r.returncode == 2 and "--work" in r.stderr and not_a_folder in r.stderr,
          "--work on a file: exit 2 naming it (%d: %s)" % (r.returncode, r.stderr[-300:]))
    # Synthesised steep views of the POIs: still every POI frame fixed, the look-alike refused.
    r = run_eval("--json", "--poi-tilt", "-60", "--poi-tilt", "60")
    check(r.returncode == 0, "eval --poi-tilt exits 0: " + r.stderr[-300:])
    tilted = json.loads(r.stdout)
    for case in tilted["cases"]:
        if case["eligible"]:
            check(case["fixed"] and case["error_m"] < 0.3, "tilted " + case["sequence"] + ": fixed")
        else:
            check(not case["fixed"], "tilted " + case["sequence"] + ": refused")
    r = run_eval("--method", "nonsense")
    check(r.returncode == 2 and "--method" in r.stderr, "unknown method: exit 2")
finally:
    shutil.rmtree(work)
check.finish()
