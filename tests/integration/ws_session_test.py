#!/usr/bin/env python3
"""camnavd's WebSocket sessions end to end, with real parts: the daemon ingests the rendered
cameras (file: sources), a real WebSocket client replays a rendered walk frame by frame, and its
updates must match `camnav replay` on the same frames (same states, positions within 5 cm) and
arrive. Also the REST routes that serve the client (cameras, destinations, route, sessions,
metrics), every kind of bad message (an error, the session goes on; oversize: close 1009; a
flood of garbage: that client alone is closed), and SIGTERM closing sessions with 1001."""
import json, os, random, signal, struct, subprocess, sys, tempfile, time, urllib.parse
import urllib.request, urllib.error
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402
from daemon import start_camnavd  # noqa: E402
from wsclient import WebSocket, Closed  # noqa: E402
from openapi_check import OpenApi  # noqa: E402

CAMNAV, CAMNAVD, SRC = sys.argv[1], sys.argv[2], sys.argv[3]
# The rendered walk: given (rendered once for several tests) or rendered here.
work = os.path.abspath(sys.argv[4]) if len(sys.argv) > 4 else tempfile.mkdtemp()
scratch = tempfile.mkdtemp()
check = Checks()
SEQ = "corridor-to-kitchen"


api = None  # the daemon's OpenAPI document, once it runs
api_problems = []


def get(port, path):
    try:
        with urllib.request.urlopen("http://127.0.0.1:%d%s" % (port, path), timeout=10) as r:
            status, ctype, body = r.status, r.headers.get("Content-Type", ""), r.read()
    except urllib.error.HTTPError as e:
        status, ctype, body = e.code, e.headers.get("Content-Type", ""), e.read()
    if api:
        api_problems.extend(api.check("GET", path, status, ctype, body))
    return status, body


if not os.path.exists(os.path.join(work, "manifest.json")):
    r = subprocess.run([CAMNAV, "sim", "--scenario", os.path.join(SRC, "tests", "sim", "smoke-walk.scenario.json"),
                        "--out", work], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, "sim renders the walk: " + r.stderr[-300:])
manifest = json.load(open(os.path.join(work, "manifest.json")))
seq = [s for s in manifest["sequences"] if s["id"] == SEQ][0]
sensors = [json.loads(l) for l in open(os.path.join(work, seq["sensors"]))]
intrinsics = json.load(open(os.path.join(work, "phone", "intrinsics.json")))

# The cameras as still images (their frame at the walk's start), so that the daemon and replay
# see exactly the same camera frames.
building = json.load(open(os.path.join(work, "building.json")))
stills = {}
for cam in building["cameras"]:
    info = manifest["cameras"].get(cam["id"])
    if not info:
        continue
    index = int(seq["start_t"] * info["fps"] + 1e-9)
    stills[cam["id"]] = os.path.join(work, info["frames"] % index)
    cam["source"] = "file:" + stills[cam["id"]]
still_building = os.path.join(scratch, "still-building.json")
json.dump(building, open(still_building, "w"))

track = os.path.join(scratch, "track.jsonl")
r = subprocess.run([CAMNAV, "replay", "--building", still_building,
                    "--phone-video", os.path.join(work, "phone", SEQ, "%05d.jpg"),
                    "--phone-intrinsics", os.path.join(work, "phone", "intrinsics.json"),
                    "--sensors", os.path.join(work, seq["sensors"]), "--to", "c1", "--out", track,
                    "--semantic-out", os.path.join(scratch, "semantic.json")],
                   capture_output=True, text=True, timeout=300)
check(r.returncode == 0, "replay exits 0: " + r.stderr[-300:])
replayed = [json.loads(l) for l in open(track)]

log_lines = []
proc, port = start_camnavd(CAMNAVD, "--building", still_building, "--demo-walks", work,
                           logs=log_lines)

try:
    status, body = get(port, "/openapi.json")
    check(status == 200, "/openapi.json is served")
    api = OpenApi(json.loads(body))
    get(port, "/openapi.json")
    online = False
    for _ in range(100):
        status, body = get(port, "/api/v1/cameras")
        cams = json.loads(body)["cameras"]
        if status == 200 and cams and all(c["health"] == "online" for c in cams):
            online = True
            break
        time.sleep(0.1)
    check(online, "every camera online within 10 s: %s" % body[:300])
    check(all("source" not in c for c in cams), "camera health carries no source")
    status, body = get(port, "/readyz")
    ready = json.loads(body)
    check(status == 200 and ready["cameras"]["online"] == len(cams), "/readyz counts the cameras online")

    # The walk through the daemon, one frame at a time.
    ws = WebSocket("127.0.0.1", port)
    ws.send_json({"type": "hello", "building": building["id"], "intrinsics": intrinsics, "to": "c1"})
    welcome = ws.recv_json()
    check(welcome["type"] == "welcome" and welcome["session"], "welcome with a session id")
    updates = []
    for i, s in enumerate(sensors):
        jpeg = open(os.path.join(work, "phone", SEQ, "%05d.jpg" % i), "rb").read()
        ws.send_frame({"t": s["t"] * 1000.0, "gravity": s["gravity"], "attitude": s["attitude"]}, jpeg)
        u = ws.recv_json()
        updates.append(u)
        if i == 2:
            status, body = get(port, "/api/v1/sessions")
            listed = json.loads(body)["sessions"]
            check(any(x["id"] == welcome["session"] and x["destination"] == "c1" for x in listed),
                  "the session is listed with its destination")
    check(len(updates) == len(replayed), "an update per frame")
    check(all(u["type"] == "update" and u["latency_ms"] > 0 for u in updates), "updates with latency")
    for u, l in zip(updates, replayed):
        check(u["state"] == l["state"], "frame %d: state %s as replay's %s" % (l["frame"], u["state"], l["state"]))
        if u["position"] and l["position"]:
            d = ((u["position"][0] - l["position"][0]) ** 2 + (u["position"][1] - l["position"][1]) ** 2) ** 0.5
            check(d < 0.05, "frame %d: within 5 cm of replay (%.3f m)" % (l["frame"], d))
        else:
            check(u["position"] == l["position"], "frame %d: both without a position" % l["frame"])
    check(updates[-1]["state"] == "arrived", "the client arrives")
    check(updates[0]["instruction"] and updates[0]["route"], "instruction and route in updates")

    # The session's map points join the building's semantic map when it ends.
    ws.close()
    replay_map = json.load(open(os.path.join(scratch, "semantic.json")))
    semantic = {"points": []}
    for _ in range(50):
        status, body = get(port, "/api/v1/semantic-map")
        semantic = json.loads(body)
        if semantic["points"]:
            break
        time.sleep(0.1)
    n, n_replay = len(semantic["points"]), len(replay_map["points"])
    # (Points within 5 cm of each other are one in the building's map.)
    check(status == 200 and n_replay > 20 and 0.75 * n_replay <= n <= n_replay,
          "the semantic map holds the session's points (%d; replay's map %d)" % (n, n_replay))
    floors = {f["floor"]: f for f in semantic["floors"]}
    counts = {a["area"]: a["points"] for a in floors["L2"]["areas"]}
    check(floors["L2"]["points"] == n and counts.get("corridor", 0) > 0.5 * n,
          "per-area counts, mostly the corridor the walk went along: %s" % counts)
    status, body = get(port, "/api/v1/semantic-map?floor=L2&area=corridor")
    only = json.loads(body)["points"]
    check(status == 200 and len(only) == counts["corridor"] and all(p["area"] == "corridor" for p in only),
          "filtered by area")
    status, body = get(port, "/api/v1/semantic-map?floor=L9")
    check(status == 404 and json.loads(body)["error"]["code"] == "UNKNOWN_FLOOR", "an unknown floor: 404")
    status, body = get(port, "/api/v1/semantic-map?area=nowhere")
    check(status == 404 and json.loads(body)["error"]["code"] == "UNKNOWN_AREA", "an unknown area: 404")

    # REST for the client.
    status, body = get(port, "/api/v1/destinations?q=kitch")
    names = [d["name"] for d in json.loads(body)["destinations"]]
    check(status == 200 and "Kitchen" in names, "destinations search: %s" % names)
    status, body = get(port, "/api/v1/destinations")
    check(status == 200 and len(json.loads(body)["destinations"]) >= 5, "all destinations")
    status, body = get(port, "/api/v1/route?from=entrance&to=" + urllib.parse.quote("room 209"))
    route = json.loads(body)
    check(status == 200 and route["ok"] and route["instructions"][-1]["action"] == "arrive", "a route")
    status, body = get(port, "/api/v1/route?from=entrance&to=Rooom%20299x")
    err = json.loads(body)["error"]
    check(status == 404 and err["code"] == "UNKNOWN_PLACE", "unknown place: 404 %s" % err)
    status, body = get(port, "/api/v1/route?from=entrance")
    check(status == 400, "route without to: 400")
    status, body = get(port, "/api/v1/demo/walks")
    walks = json.loads(body)["walks"] if status == 200 else []
    check(status == 200 and [w["id"] for w in walks] == [SEQ] and len(walks[0]["gravity"]) ==
          walks[0]["frames"], "the rendered walk is offered as a demo walk")
    status, body = get(port, "/api/v1/demo/walks/%s/frames/0" % SEQ)
    check(status == 200 and body[:2] == b"\xff\xd8", "a demo walk frame is its JPEG")
    status, body = get(port, "/api/v1/demo/walks/%s/frames/9999" % SEQ)
    check(status == 404 and json.loads(body)["error"]["code"] == "UNKNOWN_FRAME",
          "a frame past the walk's end: 404")
    status, body = get(port, "/metrics")
    text = body.decode()
    check(status == 200 and "camnav_frames_processed_total %d" % len(sensors) in text,
          "metrics count the processed frames")
    check('camnav_camera_up{camera="cam-lobby"} 1' in text, "metrics show the camera up")
    check("camnav_update_latency_ms_bucket" in text, "latency histogram")

    # POST /api/v1/locate: one JPEG against the cameras' current frames.
    def post(path, body, headers):
        req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path), data=body,
                                     headers=headers, method="POST")
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                status, ctype, raw = r.status, r.headers.get("Content-Type", ""), r.read()
        except urllib.error.HTTPError as e:
            status, ctype, raw = e.code, e.headers.get("Content-Type", ""), e.read()
        api_problems.extend(api.check("POST", path, status, ctype, raw))
        return status, json.loads(raw)
    truth = [json.loads(l) for l in open(os.path.join(work, seq["truth"]))]
    jpeg3 = open(os.path.join(work, "phone", SEQ, "00003.jpg"), "rb").read()
    status, fix = post("/api/v1/locate", jpeg3, {"X-Camnav-Intrinsics": json.dumps(intrinsics),
                                                "X-Camnav-Gravity": json.dumps(sensors[3]["gravity"])})
    check(status == 200 and fix["ok"], "POST locate fixes a frame: %s" % fix)
    if status == 200:
        e = ((fix["position"][0] - truth[3]["position"][0]) ** 2 + (fix["position"][1] - truth[3]["position"][1]) ** 2) ** 0.5
        check(e < 0.3, "POST locate within 0.3 m (%.2f)" % e)
        check(fix["camera"] and fix["poi"] and fix["elapsed_ms"] > 0, "the answer of camnav locate --json")
    # The same as a form, as curl -F (or an HTML form) sends it.
    k_file = os.path.join(scratch, "k.json")
    json.dump(intrinsics, open(k_file, "w"))
    def form(*fields):
        args = ["curl", "-s", "-w", "\n%{http_code}", "http://127.0.0.1:%d/api/v1/locate" % port]
        for f in fields:
            args += ["-F", f]
        out = subprocess.run(args, capture_output=True, text=True, timeout=60).stdout
        body, code = out.rsplit("\n", 1)
        return int(code), json.loads(body)
    jpeg3_path = os.path.join(work, "phone", SEQ, "00003.jpg")
    status, form_fix = form("image=@%s;type=image/jpeg" % jpeg3_path, "intrinsics=<" + k_file,
                            "gravity=" + json.dumps(sensors[3]["gravity"]))
    check(status == 200 and form_fix["ok"] and fix["ok"] and form_fix["camera"] == fix["camera"] and
          max(abs(a - b) for a, b in zip(form_fix["position"], fix["position"])) < 1e-3,
          "POST locate as multipart/form-data: the same fix (%s)" % form_fix.get("position"))
    status, err = form("intrinsics=<" + k_file)
    check(status == 400 and err["error"]["code"] == "BAD_FORM" and "image" in err["error"]["message"],
          "a form without the image: 400 BAD_FORM naming it")
    status, err = form("image=@%s;type=image/jpeg" % jpeg3_path)
    check(status == 400 and err["error"]["code"] == "BAD_INTRINSICS", "a form without intrinsics: 400")
    status, err = post("/api/v1/locate", b"--x\r\nno end", {"Content-Type": "multipart/form-data; boundary=x"})
    check(status == 400 and err["error"]["code"] == "BAD_FORM", "a broken multipart body: 400 BAD_FORM")
    status, err = post("/api/v1/locate", jpeg3, {})
    check(status == 400 and err["error"]["code"] == "BAD_INTRINSICS", "POST locate without intrinsics: 400")

    # POST /api/v1/calibrate: OpenCV's sample chessboard photos (opencv-doc) as a form.
    def multipart(parts):
        boundary = "camnav-test-boundary"
        body = b""
        for name, data in parts:
            body += ("--%s\r\nContent-Disposition: form-data; name=\"%s\"\r\n\r\n" % (boundary, name)).encode()
            body += data + b"\r\n"
        return body + ("--%s--\r\n" % boundary).encode(), {"Content-Type": "multipart/form-data; boundary=" + boundary}
    samples = "/usr/share/doc/opencv-doc/examples/data"
    photos = [open(os.path.join(samples, "left%02d.jpg" % i), "rb").read() for i in (1, 2, 3, 4, 5, 6)]
    body, headers = multipart([("pattern", b'{"columns": 9, "rows": 6, "square_mm": 25}')] +
                              [("image", p) for p in photos])
    status, cal = post("/api/v1/calibrate", body, headers)
    check(status == 200 and cal["ok"] and abs(cal["intrinsics"]["fx"] - 536) < 0.03 * 536 and cal["views"] == 6,
          "POST calibrate: the camera from 6 chessboard photos (fx %s)" % cal.get("intrinsics", {}).get("fx"))
    body, headers = multipart([("image", photos[0])])
    status, err = post("/api/v1/calibrate", body, headers)
    check(status == 422 and err["error"]["code"] == "NOT_ENOUGH_VIEWS", "POST calibrate with one photo: 422")
    status, err = post("/api/v1/calibrate", jpeg3, {"Content-Type": "image/jpeg"})
    check(status == 400 and err["error"]["code"] == "BAD_FORM", "POST calibrate without a form: 400")
    status, err = post("/api/v1/locate", b"not a jpeg", {"X-Camnav-Intrinsics": json.dumps(intrinsics)})
    check(status == 400 and err["error"]["code"] == "BAD_IMAGE", "POST locate of garbage: 400 BAD_IMAGE")
    small = dict(intrinsics, width=320, height=240, cx=160, cy=120)
    status, err = post("/api/v1/locate", jpeg3, {"X-Camnav-Intrinsics": json.dumps(small)})
    check(status == 400 and err["error"]["code"] == "SIZE_MISMATCH", "POST locate of the wrong size: 400")
    status, err = post("/api/v1/locate?method=magic", jpeg3, {"X-Camnav-Intrinsics": json.dumps(intrinsics)})
    check(status == 400 and err["error"]["code"] == "BAD_QUERY", "POST locate with an unknown method: 400")

    # Bad messages: an error each, the session goes on.
    bad = WebSocket("127.0.0.1", port)
    def expect_error(code, what):
        m = bad.recv_json()
        check(m["type"] == "error" and m["code"] == code, "%s -> %s (%s)" % (what, code, m))
    jpeg0 = open(os.path.join(work, "phone", SEQ, "00000.jpg"), "rb").read()
    bad.send_frame({"t": 0}, jpeg0)
    expect_error("NOT_STARTED", "a frame before hello")
    bad.send_text("{not json")
    expect_error("BAD_JSON", "bad JSON")
    bad.send_json({"type": "dance"})
    expect_error("UNKNOWN_TYPE", "unknown type")
    bad.send_json({"type": "hello", "building": "elsewhere", "intrinsics": intrinsics})
    expect_error("WRONG_BUILDING", "another building")
    bad.send_json({"type": "hello", "intrinsics": {"width": -3}})
    expect_error("BAD_INTRINSICS", "bad intrinsics")
    bad.send_json({"type": "hello", "intrinsics": intrinsics, "to": "Nowhere at all"})
    check(bad.recv_json()["type"] == "welcome", "hello after errors is welcome")
    m = bad.recv_json()
    check(m["code"] == "UNKNOWN_DESTINATION" and "did you mean" in m["message"], "unknown destination with suggestions")
    bad.send_binary(b"\x00\x00")
    expect_error("BAD_FRAME", "a frame shorter than its header")
    bad.send_binary(struct.pack(">I", 1000) + b"{}")
    expect_error("BAD_FRAME", "a header length past the end")
    bad.send_frame({"t": "soon"}, jpeg0)
    expect_error("BAD_FRAME", "t not a number")
    bad.send_frame({"t": 0, "gravity": [0, 0]}, jpeg0)
    expect_error("BAD_GRAVITY", "gravity of two numbers")
    bad.send_frame({"t": 0, "attitude": [2, 0, 0, 0]}, jpeg0)
    expect_error("BAD_ATTITUDE", "an attitude that is not a unit quaternion")
    bad.send_frame({"t": 0, "attitude": [1, 0, 0]}, jpeg0)
    expect_error("BAD_ATTITUDE", "an attitude of three numbers")
    bad.send_frame({"t": 0, "steps": "many"}, jpeg0)
    expect_error("BAD_STEPS", "a step count that is not a number")
    bad.send_frame({"t": 0, "steps": -2}, jpeg0)
    expect_error("BAD_STEPS", "a negative step count")
    bad.send_frame({"t": 0}, b"GIF89a not a jpeg")
    expect_error("BAD_JPEG", "not a JPEG")
    w, h = 100, 50
    fake = b"\xff\xd8\xff\xc0\x00\x11\x08" + struct.pack(">HH", h, w) + b"\x03" + b"\x00" * 9
    bad.send_frame({"t": 0}, fake)
    expect_error("SIZE_MISMATCH", "a JPEG of another size")
    w, h = intrinsics["width"], intrinsics["height"]
    fake = b"\xff\xd8\xff\xc0\x00\x11\x08" + struct.pack(">HH", h, w) + b"\x03" + b"\x00" * 9 + b"\xff\xd9"
    bad.send_frame({"t": 0}, fake)
    expect_error("BAD_JPEG", "a JPEG that does not decode")
    bad.send_frame({"t": 100, "gravity": sensors[0]["gravity"], "attitude": sensors[0]["attitude"]}, jpeg0)
    m = bad.recv_json()
    check(m["type"] == "update", "a good frame after the bad ones is processed")
    # Rate limits: 20 text messages and 30 frames per second (in bursts of as many).
    for _ in range(25):
        bad.send_json({"type": "to", "to": "Kitchen"})
    def drain(quiet_s):
        out = []
        bad.sock.settimeout(quiet_s)
        try:
            while True:
                out.append(bad.recv_json())
        except OSError:
            pass
        bad.sock.settimeout(30)
        return out
    texts = drain(1.0)
    check(texts and all(m["type"] == "error" and m["code"] == "RATE_LIMITED" for m in texts) and
          5 <= len(texts) < 25, "25 texts at once: those over 20 a second refused with RATE_LIMITED (%d)" % len(texts))
    time.sleep(1.0)
    for i in range(45):
        bad.send_frame({"t": 200 + i, "gravity": sensors[0]["gravity"]}, jpeg0)
    replies = drain(3.0)
    seen = [m.get("code") or m["type"] for m in replies]
    dropped = sum(m.get("dropped", 0) for m in replies)
    check("RATE_LIMITED" in seen, "45 frames at once: RATE_LIMITED (%s)" % seen[:5])
    check(seen.count("RATE_LIMITED") == 1, "the rate error is said once per second, not per frame: %s" % seen)
    check(0 < seen.count("update") < 45 and dropped > 0,
          "frames over the rate or waiting behind newer ones are dropped (%d updates, %d dropped)"
          % (seen.count("update"), dropped))

    # Oversize: closed with 1009.
    big = WebSocket("127.0.0.1", port)
    big.send_json({"type": "hello", "intrinsics": intrinsics})
    big.recv_json()
    try:
        # The frame header declares 5 MiB; the server refuses it from the header.
        big.sock.sendall(b"\x82\xff" + struct.pack(">Q", 5 << 20) + os.urandom(4) + b"\x00" * 65536)
        m = big.recv()
        code = None
    except Closed as e:
        code = e.code
    except OSError:
        code = "reset"
    check(code == 1009, "a 5 MiB message closes with 1009 (%s)" % code)

    # A flood of garbage from one client; a second client's session goes on.
    rng = random.Random(7)
    flood = WebSocket("127.0.0.1", port)
    other = WebSocket("127.0.0.1", port)
    other.send_json({"type": "hello", "intrinsics": intrinsics, "to": "c1"})
    other.recv_json()
    closed_code = None
    try:
        for i in range(1000):
            kind = rng.randrange(4)
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
            if kind == 0:
                flood.send_text(data.decode("latin-1"))
            elif kind == 1:
                flood.send_binary(data)
            elif kind == 2:
                flood.send_json({"type": rng.choice(["hello", "to", "x"]), "to": rng.random()})
            else:
                flood.send_frame({"t": rng.random()}, data)
    except OSError:
        pass
    try:
        while True:
            m = flood.recv_json()
            check(m["type"] in ("error", "welcome", "update"), "flood: only errors back")
    except Closed as e:
        closed_code = e.code
    except (OSError, ValueError):
        closed_code = "reset"
    check(closed_code in (1008, 1006, "reset"), "the flooding client is closed (%s)" % closed_code)
    other.send_frame({"t": 0, "gravity": sensors[0]["gravity"]}, jpeg0)
    m = other.recv_json()
    check(m["type"] == "update" and m["position"], "the other client's session goes on: %s" % m.get("state"))
    status, _ = get(port, "/livez")
    check(status == 200, "the daemon is alive after the flood")
    for path in ("/api/v1/building", "/api/v1/floors/L2/image", "/api/v1/floors/L9/image",
                 "/api/v1/destinations?q=%zz", "/api/v1/route?from=entrance&to=stairs&accessible=1"):
        get(port, path)
    check(not api_problems, "every answer matches the OpenAPI document: %s" % api_problems[:5])
    undocumented = [(p, m) for p, ops in api.doc["paths"].items() for m, op in ops.items()
                    if p != "/api/v1/ws" and "security" not in op  # admin: admin_test.py
                    and not any(s[0] == p and s[1] == m for s in api.seen)]
    check(not undocumented, "every documented route was checked: %s" % undocumented)

    # SIGTERM: sessions are closed with 1001, the daemon ends within 5 s.
    t0 = time.time()
    proc.send_signal(signal.SIGTERM)
    try:
        other.recv()
        code = None
    except Closed as e:
        code = e.code
    check(code == 1001, "an open session is closed with 1001 on shutdown (%s)" % code)
    proc.wait(timeout=10)
    check(time.time() - t0 < 5.0, "stopped in %.1f s" % (time.time() - t0))
    check(proc.returncode == 0, "exit 0 after SIGTERM")
    check(not any('"credentials"' in l for l in log_lines), "no credentials in logs")
finally:
    if proc.poll() is None:
        proc.kill()
check.finish()
