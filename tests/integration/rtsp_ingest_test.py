#!/usr/bin/env python3
"""camnavd's camera ingest against a real RTSP server on loopback (GStreamer's, scripts/rtsp-serve)
serving rendered footage. Killing and restarting the server 20 times: each time the camera is
online again within one backoff step + 2 s. Freezing it (SIGSTOP): `stalled` within 10 s, and
online again after SIGCONT. Afterwards the daemon's file descriptors and threads are back to
where they were. Credentials in a camera's URL never appear in answers, metrics or logs."""
import json, math, os, signal, socket, subprocess, sys, tempfile, threading, time
import urllib.request, urllib.error
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402
from daemon import start_camnavd  # noqa: E402

CAMNAVD, SRC, WORK = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
RTSP_SERVE = os.path.join(SRC, "scripts", "rtsp-serve")
CYCLES = int(os.environ.get("CAMNAV_RTSP_CYCLES", "20"))
check = Checks()
scratch = tempfile.mkdtemp()
SECRET = "s3cret-pa55"
BACKOFF_INITIAL_S, BACKOFF_MAX_S = 0.5, 10.0  # IngestOptions' defaults


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def get(port, path):
    try:
        with urllib.request.urlopen("http://127.0.0.1:%d%s" % (port, path), timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


manifest = json.load(open(os.path.join(WORK, "manifest.json")))
rtsp_port = free_port()
pattern = os.path.join(WORK, manifest["cameras"]["cam-lobby"]["frames"])


def start_rtsp():
    p = subprocess.Popen([RTSP_SERVE, "--port", str(rtsp_port), "--fps", "2", "cam-lobby=" + pattern],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    if not line.startswith("{"):
        p.kill()
        raise SystemExit("rtsp-serve did not start: " + line + p.stderr.read())
    return p


building = json.load(open(os.path.join(WORK, "building.json")))
building["cameras"] = [c for c in building["cameras"] if c["id"] == "cam-lobby"]
building["cameras"][0]["source"] = "rtsp://viewer:%s@127.0.0.1:%d/cam-lobby" % (SECRET, rtsp_port)
building["cameras"][0]["fps"] = 2
building["pois"] = [p for p in building["pois"] if all(v == "cam-lobby" for v in p.get("views", {}))]
path = os.path.join(scratch, "rtsp-building.json")
json.dump(building, open(path, "w"))

rtsp = start_rtsp()
logs = []
proc, port = start_camnavd(CAMNAVD, "--building", path, logs=logs)
errs = []
threading.Thread(target=lambda: errs.extend(iter(proc.stderr.readline, "")), daemon=True).start()


def camera():
    status, body = get(port, "/api/v1/cameras")
    return json.loads(body)["cameras"][0]


def wait_for(health, timeout):
    t0 = time.time()
    while time.time() - t0 < timeout:
        c = camera()
        if c["health"] == health:
            return time.time() - t0, c
        time.sleep(0.05)
    return None, camera()


def counts():
    return (len(os.listdir("/proc/%d/fd" % proc.pid)), len(os.listdir("/proc/%d/task" % proc.pid)))


try:
    took, c = wait_for("online", 15)
    check(took is not None, "the RTSP camera comes online (%s)" % c)
    time.sleep(2.0)
    check(2.0 * 0.6 <= camera()["fps"] <= 2.0 * 1.3, "kept at the configured 2 fps (%.1f)" % camera()["fps"])
    baseline = counts()

    worst, slowest = -99.0, 0.0
    for cycle in range(CYCLES):
        rtsp.kill()
        rtsp.wait()
        down_at = time.time()
        took, c = wait_for("offline", 10)
        check(took is not None, "cycle %d: offline after the server is killed (%s)" % (cycle, c["health"]))
        time.sleep(0.5 + (cycle % 3) * 0.5)
        rtsp = start_rtsp()
        up_at = time.time()
        down = up_at - down_at
        # The longest step the backoff can have reached after `down` seconds of failures (its
        # delays are at least half their base: n failures take at least 0.25 (2^n - 1) s).
        step = min(BACKOFF_MAX_S, BACKOFF_INITIAL_S * (4 * down + 1))
        took, c = wait_for("online", step + 2.0 + 1.0)
        ok = took is not None and took <= step + 2.0
        worst = max(worst, (took if took is not None else 99) - step)
        slowest = max(slowest, took if took is not None else 99)
        check(ok, "cycle %d: online %.2f s after the restart (backoff step %.2f s + 2 s; camera %s)" %
              (cycle, took if took is not None else -1, step, "" if ok else json.dumps(c)))
    opens = [json.loads(l).get("open_s") for l in logs if '"camera connected"' in l]
    check(len(opens) > CYCLES and all(isinstance(o, float) for o in opens),
          "every opening is logged with its time (%s)" % opens)
    print("restarts: %d, slowest recovery %.2f s, at most %.2f s beyond its backoff step; "
          "openings %d, the slowest %.2f s" % (CYCLES, slowest, worst, len(opens),
                                                max((o for o in opens if o is not None), default=-1)))
    check(camera()["reconnects"] >= CYCLES, "reconnects counted (%d)" % camera()["reconnects"])

    # Frozen: stalled within 10 s; back online after SIGCONT.
    rtsp.send_signal(signal.SIGSTOP)
    took, c = wait_for("stalled", 10)
    check(took is not None, "stalled within 10 s of SIGSTOP (%s after %s)" % (c["health"], took))
    print("stalled after %.1f s" % (took or -1))
    rtsp.send_signal(signal.SIGCONT)
    took, c = wait_for("online", 25)
    check(took is not None, "online again after SIGCONT (%s)" % c)

    # Resources back to the baseline (a few seconds for the old stream's threads to end).
    now = counts()
    for _ in range(50):
        now = counts()
        if now[0] <= baseline[0] and now[1] <= baseline[1]:
            break
        time.sleep(0.1)
    check(now[0] <= baseline[0], "file descriptors back to the baseline (%d, was %d)" % (now[0], baseline[0]))
    check(now[1] <= baseline[1], "threads back to the baseline (%d, was %d)" % (now[1], baseline[1]))
    print("fds %d -> %d, threads %d -> %d" % (baseline[0], now[0], baseline[1], now[1]))

    # Credentials stay out of everything.
    everything = get(port, "/api/v1/cameras")[1] + get(port, "/metrics")[1] + \
        get(port, "/api/v1/building")[1] + get(port, "/readyz")[1]
    check(SECRET.encode() not in everything, "no credentials in the API or metrics")
finally:
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
    rtsp.kill()
time.sleep(0.2)
check(not any(SECRET in l for l in logs + errs), "no credentials in the logs")
check(proc.returncode == 0, "camnavd stops cleanly (%s)" % proc.returncode)
check.finish()
