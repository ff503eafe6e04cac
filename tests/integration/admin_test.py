#!/usr/bin/env python3
"""camnavd's admin routes and storage, end to end: every admin route answers 401 without the
bearer token (and with a wrong one), failures are rate-limited (429); PUT building validates and
lists every problem with its path, stores a version and switches to it without dropping an
open WebSocket session; versions and rollback; a restart with only --data serves the stored
version. Then 50 times kill -9 during uploads: the database passes PRAGMA integrity_check and
holds every version whose upload was acknowledged, with sessions being recorded meanwhile."""
import json, os, random, signal, subprocess, sys, tempfile, threading, time, sqlite3
import urllib.request, urllib.error
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402
from daemon import start_camnavd  # noqa: E402
from wsclient import WebSocket  # noqa: E402
from openapi_check import OpenApi  # noqa: E402
API = OpenApi(json.load(open(os.path.join(sys.argv[2], "server", "api", "openapi.json"))))
api_problems = []

CAMNAVD, SRC, WALK = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
KILLS = int(os.environ.get("CAMNAV_KILL_CYCLES", "50"))
DEMO = os.path.join(SRC, "floorplans", "demo", "building.json")
check = Checks()
work = tempfile.mkdtemp()
TOKEN = "adm-" + os.urandom(12).hex()
token_file = os.path.join(work, "token")
open(token_file, "w").write(TOKEN + "\n")
demo = json.load(open(DEMO))
# The floor image by absolute path, so that uploaded copies find it.
for f in demo["floors"]:
    if "image" in f:
        f["image"]["path"] = os.path.join(os.path.dirname(DEMO), f["image"]["path"])


def start(*args):
    return start_camnavd(CAMNAVD, *args)


def call(port, method, path, body=None, token=TOKEN, timeout=10):
    headers = {"Authorization": "Bearer " + token} if token else {}
    data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path), data=data,
                                 headers=headers, method=method)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            status, headers, raw = r.status, r.headers, r.read()
    except urllib.error.HTTPError as e:
        status, headers, raw = e.code, e.headers, e.read()
    api_problems.extend(API.check(method, path, status, headers.get("Content-Type", ""), raw))
    return status, headers, json.loads(raw) if "json" in headers.get("Content-Type", "") else raw


data = os.path.join(work, "data")
proc, port = start("--building", DEMO, "--data", data, "--admin-token-file", token_file)
ADMIN = [("PUT", "/api/v1/building", demo), ("GET", "/api/v1/building/versions", None),
         ("POST", "/api/v1/building/rollback", {"version": 1}),
         ("GET", "/api/v1/cameras/cam-lobby/snapshot", None)]
try:
    for method, path, body in ADMIN:
        status, headers, err = call(port, method, path, body, token=None)
        check(status == 401 and err["error"]["code"] == "UNAUTHORIZED" and
              headers.get("WWW-Authenticate") == "Bearer", "%s %s without a token: 401" % (method, path))
        status, _, _ = call(port, method, path, body, token="wrong-token-0123456789")
        check(status == 401, "%s %s with a wrong token: 401" % (method, path))
    status, _, v = call(port, "GET", "/api/v1/building/versions")
    check(status == 200 and len(v["versions"]) == 1 and v["versions"][0]["active"], "one stored version: %s" % v)
    # The demo building's cameras are RTSP sources nobody serves here: no frame to show.
    status, _, err = call(port, "GET", "/api/v1/cameras/cam-lobby/snapshot")
    check(status == 503 and err["error"]["code"] == "NO_FRAME", "a snapshot before any frame: 503")
    status, _, err = call(port, "GET", "/api/v1/cameras/cam-nope/snapshot")
    check(status == 404 and err["error"]["code"] == "UNKNOWN_CAMERA", "a snapshot of no camera: 404")

    bad = json.loads(json.dumps(demo))
    bad["links"][0]["from"] = "nowhere"
    del bad["floors"][0]["id"]
    status, _, err = call(port, "PUT", "/api/v1/building", bad)
    paths = [p["path"] for p in err["error"].get("problems", [])]
    check(status == 422 and err["error"]["code"] == "INVALID_BUILDING" and len(paths) >= 2,
          "an invalid building: 422 with every problem (%s)" % paths)
    check(any(p.startswith("/links/0") for p in paths), "the problem's path is named")
    status, _, err = call(port, "PUT", "/api/v1/building", b"{not json")
    check(status == 422, "a body that is not JSON: 422")

    # A session open across the switch.
    intrinsics = json.load(open(os.path.join(WALK, "phone", "intrinsics.json")))
    jpeg = open(os.path.join(WALK, "phone", "corridor-to-kitchen", "00000.jpg"), "rb").read()
    ws = WebSocket("127.0.0.1", port)
    ws.send_json({"type": "hello", "intrinsics": intrinsics, "to": "Kitchen"})
    check(ws.recv_json()["type"] == "welcome", "a session starts")
    ws.send_frame({"t": 0}, jpeg)
    check(ws.recv_json()["type"] == "update", "an update before the switch")

    renamed = json.loads(json.dumps(demo))
    renamed["name"] = "Demo office, version 2"
    status, _, put = call(port, "PUT", "/api/v1/building", renamed)
    check(status == 200 and put["version"] == 2, "PUT stores version 2: %s" % put)
    status, _, b = call(port, "GET", "/api/v1/building", token=None)
    check(b["name"] == "Demo office, version 2", "the new version is served")
    ws.send_frame({"t": 100}, jpeg)
    m = ws.recv_json()
    check(m["type"] == "update", "the open session goes on after the switch (%s)" % m.get("type"))
    status, _, again = call(port, "PUT", "/api/v1/building", renamed)
    check(status == 200 and again["version"] == 2, "the same text again is the same version")
    status, _, v = call(port, "GET", "/api/v1/building/versions")
    check([x["version"] for x in v["versions"]] == [1, 2] and v["versions"][1]["active"], "two versions, 2 active")

    status, _, r = call(port, "POST", "/api/v1/building/rollback", {"version": 1})
    check(status == 200 and r["version"] == 1, "rollback to 1")
    status, _, b = call(port, "GET", "/api/v1/building", token=None)
    check(b["name"] == demo["name"], "version 1 is served again")
    status, _, _ = call(port, "POST", "/api/v1/building/rollback", {"version": 99})
    check(status == 404, "rollback to an unknown version: 404")
    status, _, _ = call(port, "POST", "/api/v1/building/rollback", b"[]")
    check(status == 400, "rollback without a version: 400")

    # Failed logins are limited: after 10 in a minute even the right token waits.
    codes = [call(port, "GET", "/api/v1/building/versions", token="guess-%d-xxxxxxxx" % i)[0] for i in range(12)]
    check(codes[-1] == 429, "repeated failures: 429 (%s)" % codes)
    check(call(port, "GET", "/api/v1/building/versions")[0] == 429, "limited for everyone for a while")
    ws.close()
    check(not api_problems, "admin answers match the OpenAPI document: %s" % api_problems[:5])
    admin_ops = [(p, m) for p, ops in API.doc["paths"].items() for m, op in ops.items() if "security" in op]
    check(all(any(x[0] == p and x[1] == m and x[2] == "401" for x in API.seen) for p, m in admin_ops),
          "every documented admin route was checked for 401")
finally:
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=10)

# The session's summary and trajectory were recorded (and no frame was written anywhere).
db = sqlite3.connect(os.path.join(data, "camnav.db"))
rows = db.execute("SELECT id, frames FROM sessions").fetchall()
check(any(frames >= 2 for _, frames in rows), "the session is recorded: %s" % rows)
points = db.execute("SELECT count(*) FROM trajectory_points").fetchone()[0]
check(points >= 2, "its trajectory is recorded (%d points)" % points)
files = [f for f in os.listdir(data) if not f.startswith("camnav.db")]
check(not files, "nothing but the database in --data: %s" % files)
db.close()

# Restart from the data folder alone: the active version (1).
proc, port = start("--data", data)
try:
    status, _, b = call(port, "GET", "/api/v1/building", token=None)
    check(status == 200 and b["name"] == demo["name"], "a restart with --data serves the stored version")
finally:
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=10)

# kill -9 during uploads.
data2 = os.path.join(work, "data2")
acknowledged = {}  # version -> name
rng = random.Random(5)
for cycle in range(KILLS):
    proc, port = start("--building", DEMO, "--data", data2, "--admin-token-file", token_file)
    stop = threading.Event()

    def upload():
        i = 0
        while not stop.is_set():
            body = json.loads(json.dumps(demo))
            body["name"] = "kill %d upload %d" % (cycle, i)
            i += 1
            try:
                status, _, r = call(port, "PUT", "/api/v1/building", body, timeout=5)
            except Exception:
                return
            if status == 200:
                acknowledged[r["version"]] = body["name"]
    def session():
        try:
            ws = WebSocket("127.0.0.1", port, timeout=5)
            ws.send_json({"type": "hello", "intrinsics": intrinsics})
            ws.recv_json()
            i = 0
            while not stop.is_set():
                ws.send_frame({"t": i * 100}, jpeg)
                ws.recv_json()
                i += 1
        except Exception:
            return
    threads = [threading.Thread(target=upload) for _ in range(2)] + [threading.Thread(target=session)]
    for t in threads:
        t.start()
    time.sleep(rng.uniform(0.05, 0.4))
    proc.kill()
    proc.wait()
    stop.set()
    for t in threads:
        t.join()
db = sqlite3.connect(os.path.join(data2, "camnav.db"))
check(db.execute("PRAGMA integrity_check").fetchone()[0] == "ok", "integrity_check after %d kills" % KILLS)
stored = {v: json.loads(t)["name"] for v, t in db.execute("SELECT version, text FROM building_versions")}
missing = [v for v in acknowledged if stored.get(v) != acknowledged[v]]
check(len(acknowledged) > KILLS, "uploads were acknowledged (%d)" % len(acknowledged))
check(not missing, "every acknowledged upload is stored (%d missing)" % len(missing))
check(db.execute("SELECT count(*) FROM building_versions WHERE active = 1").fetchone()[0] == 1,
      "exactly one active version")
recorded = db.execute("SELECT count(*) FROM sessions").fetchone()[0]
check(recorded > 0, "sessions were recorded between the kills (%d)" % recorded)
print("kill -9 cycles: %d, acknowledged uploads: %d, all stored; %d sessions recorded" %
      (KILLS, len(acknowledged), recorded))
check.finish()
