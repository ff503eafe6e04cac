#!/usr/bin/env python3
"""camnavd serving HTTPS and WSS on its port (--tls-cert/--tls-key), end to end with a
certificate made here by openssl: /readyz and the web page over HTTPS verified against it, a
phone session over WSS, --healthcheck over TLS; a plain-HTTP client on the TLS port is refused
without disturbing the others; bad TLS settings stop camnavd at start with exit 2 naming the
file."""
import json, os, ssl, subprocess, sys, tempfile, urllib.request, urllib.error
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402
from daemon import start_camnavd  # noqa: E402
from wsclient import WebSocket  # noqa: E402

CAMNAVD, SRC, WALK = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
check = Checks()
work = tempfile.mkdtemp()


def make_cert(name):
    cert, key = os.path.join(work, name + ".crt"), os.path.join(work, name + ".key")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key,
                    "-out", cert, "-days", "2", "-subj", "/CN=localhost",
                    "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"],
                   check=True, capture_output=True)
    return cert, key


cert, key = make_cert("camnavd")
other_cert, other_key = make_cert("other")
building = os.path.join(WALK, "building.json")
tls = ssl.create_default_context(cafile=cert)

proc, port = start_camnavd(CAMNAVD, "--building", building, "--tls-cert", cert, "--tls-key", key)
try:
    def get(path):
        try:
            with urllib.request.urlopen("https://127.0.0.1:%d%s" % (port, path), context=tls,
                                        timeout=10) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()

    status, body = get("/readyz")
    check(status == 200 and json.loads(body)["ready"], "GET /readyz over HTTPS, certificate verified")
    status, body = get("/")
    check(status == 200 and b"<html" in body, "the web page over HTTPS")

    # A plain-HTTP client on the TLS port: refused (the TLS handshake fails), nothing else.
    try:
        urllib.request.urlopen("http://127.0.0.1:%d/readyz" % port, timeout=5).read()
        check(False, "plain HTTP on the TLS port is refused")
    except (urllib.error.URLError, ConnectionError, OSError) as e:
        check(True, "plain HTTP on the TLS port is refused (%s)" % type(e).__name__)

    intrinsics = json.load(open(os.path.join(WALK, "phone", "intrinsics.json")))
    seq = json.load(open(os.path.join(WALK, "manifest.json")))["sequences"][0]
    jpeg = open(os.path.join(WALK, seq["frames"] % 0), "rb").read()
    ws = WebSocket("127.0.0.1", port, tls=tls)
    ws.send_json({"type": "hello", "intrinsics": intrinsics, "to": seq["to"]})
    check(ws.recv_json()["type"] == "welcome", "a phone session over WSS starts")
    ws.send_frame({"t": 0}, jpeg)
    update = ws.recv_json()
    check(update["type"] == "update" and update["frame"] == 0, "and gets an update for its frame")
    ws.close()
    status, _ = get("/readyz")
    check(status == 200, "camnavd goes on")

    r = subprocess.run([CAMNAVD, "--healthcheck", "--listen", "127.0.0.1:%d" % port,
                        "--tls-cert", cert, "--tls-key", key], capture_output=True, text=True,
                       timeout=10)
    check(r.returncode == 0, "--healthcheck over TLS: exit 0 (%s)" % r.stderr.strip())
finally:
    proc.terminate()
    check(proc.wait(timeout=10) == 0, "camnavd stops cleanly")

for args, named in [(["--tls-cert", os.path.join(work, "missing.crt"), "--tls-key", key], "missing.crt"),
                    (["--tls-cert", cert, "--tls-key", other_key], "mismatch"),
                    (["--tls-cert", key, "--tls-key", key], "not a readable PEM certificate"),
                    (["--tls-cert", cert], "go together")]:
    r = subprocess.run([CAMNAVD, "--building", building, "--listen", "127.0.0.1:0", *args],
                       capture_output=True, text=True, timeout=20)
    check(r.returncode == 2 and named in r.stderr, "bad TLS settings (%s): exit 2 naming it: %s" %
          (named, r.stderr.strip()[-160:]))
check.finish()
