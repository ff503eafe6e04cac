#!/usr/bin/env python3
"""camnavd end to end: starts the real daemon on a free loopback port, talks HTTP to it, checks
--healthcheck, and that SIGTERM stops it cleanly within 5 s. Also: a bad building file stops it
at start with exit 2 and the problem's JSON path."""
import json, os, signal, socket, subprocess, sys, tempfile, time, urllib.request, urllib.error
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402
from daemon import start_camnavd  # noqa: E402

CAMNAVD, SRC = sys.argv[1], sys.argv[2]
DEMO = os.path.join(SRC, "floorplans", "demo", "building.json")
check = Checks()

def get(base, path, method="GET"):
    req = urllib.request.Request(base + path, method=method)
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, r.headers, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers, e.read()

def start(building, *extra):
    return start_camnavd(CAMNAVD, "--building", building, *extra)

proc, port = start(DEMO)
base = "http://127.0.0.1:%d" % port
try:
    status, _, body = get(base, "/livez")
    check(status == 200, "/livez answers 200")
    status, _, body = get(base, "/readyz")
    check(status == 200 and json.loads(body)["building"] == "demo-office", "/readyz names the building")
    status, headers, body = get(base, "/api/v1/building")
    doc = json.loads(body)
    check(status == 200 and doc["id"] == "demo-office", "/api/v1/building serves the building")
    check(b"rtsp://" not in body, "camera sources are not served")
    check(len(doc["cameras"]) == 3 and len(doc["pois"]) == 5, "cameras and POIs are listed")
    status, headers, body = get(base, "/api/v1/floors/L2/image")
    check(status == 200 and body[:4] == b"\x89PNG", "the floor image is served")
    status, headers, body = get(base, "/")
    check(status == 200 and b"<html" in body, "the web client is served at /")
    status, _, body = get(base, "/api/v1/nope")
    check(status == 404 and json.loads(body)["error"]["code"] == "NOT_FOUND", "unknown routes get a JSON 404")
    status, _, _ = get(base, "/api/v1/building", method="DELETE")
    check(status == 405, "DELETE is refused")
    hc = subprocess.run([CAMNAVD, "--healthcheck", "--listen", "127.0.0.1:%d" % port],
                        capture_output=True, text=True, timeout=10)
    check(hc.returncode == 0, "--healthcheck exits 0 on a ready daemon")
    # The request body limit (8 MiB): refused from the header alone, with a JSON 413.
    big = socket.create_connection(("127.0.0.1", port), timeout=5)
    big.sendall(b"POST /api/v1/locate HTTP/1.1\r\nHost: x\r\nContent-Length: 9437184\r\n\r\n")
    reply = big.recv(4096)
    big.close()
    check(reply.startswith(b"HTTP/1.1 413") and b"TOO_LARGE" in reply, "oversize body: 413 TOO_LARGE")
    status, _, _ = get(base, "/livez")
    check(status == 200, "still serving after an oversize request")
    # Huge headers: 431 with a JSON error.
    huge = socket.create_connection(("127.0.0.1", port), timeout=5)
    huge.sendall(b"GET /livez HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 40000 + b"\r\n\r\n")
    reply = huge.recv(4096)
    huge.close()
    check(reply.startswith(b"HTTP/1.1 431") and b"HEADERS_TOO_LARGE" in reply, "huge headers: 431")
    status, _, _ = get(base, "/livez")
    check(status == 200, "still serving after huge headers")
    # An idle keep-alive connection must not hold up shutdown.
    idle = socket.create_connection(("127.0.0.1", port))
    idle.sendall(b"GET /livez HTTP/1.1\r\nHost: x\r\n\r\n")
    idle.recv(4096)
finally:
    t0 = time.time()
    proc.send_signal(signal.SIGTERM)
    try:
        rc = proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = None
    elapsed = time.time() - t0
check(rc == 0, "SIGTERM: exit code 0 (got %r)" % rc)
check(elapsed <= 5.0, "SIGTERM: stopped within 5 s (took %.2f s)" % elapsed)

hc = subprocess.run([CAMNAVD, "--healthcheck", "--listen", "127.0.0.1:%d" % port],
                    capture_output=True, text=True, timeout=10)
check(hc.returncode != 0, "--healthcheck fails when nothing listens")

bad = os.path.join(SRC, "tests", "config", "bad", "27-camera-fx-negative.json")
run = subprocess.run([CAMNAVD, "--building", bad, "--listen", "127.0.0.1:0"],
                     capture_output=True, text=True, timeout=20, env=dict(os.environ, CAM_USER="u", CAM_PASS="p"))
check(run.returncode == 2, "a bad building file: exit 2 (got %d)" % run.returncode)
check("/cameras/0/intrinsics/fx" in run.stderr, "a bad building file: the problem's path is printed")
run = subprocess.run([CAMNAVD, "--building", DEMO, "--listen", "nonsense"],
                     capture_output=True, text=True, timeout=20)
check(run.returncode == 2 and "--listen" in run.stderr, "a bad --listen: exit 2 naming it")

# --config daemon.json: the same settings; relative paths from the file's folder; the command
# line on top; unknown or mistyped settings refused by name.
conf_dir = tempfile.mkdtemp()
conf = os.path.join(conf_dir, "daemon.json")
json.dump({"building": os.path.relpath(DEMO, conf_dir), "listen": "127.0.0.1:1", "io_threads": 1}, open(conf, "w"))
try:
    proc2, port2 = start_camnavd(CAMNAVD, "--config", conf)
except SystemExit:
    proc2, port2 = None, None
check(port2 not in (None, 1), "--config with --listen on top starts (port %s)" % port2)
if port2:
    status, _, body = get("http://127.0.0.1:%d" % port2, "/readyz")
    check(status == 200 and json.loads(body)["building"] == "demo-office", "--config: the building from the file")
if proc2:
    proc2.send_signal(signal.SIGTERM)
    proc2.wait(timeout=10)
for content, what in (({"bulding": "x"}, "/bulding"), ({"io_threads": "two"}, "/io_threads"), ("[1]", "object")):
    open(conf, "w").write(content if isinstance(content, str) else json.dumps(content))
    run = subprocess.run([CAMNAVD, "--config", conf], capture_output=True, text=True, timeout=20)
    check(run.returncode == 2 and what in run.stderr, "a bad config (%s): exit 2 naming it: %s" % (what, run.stderr.strip()))

check.finish()
