#!/usr/bin/env python3
"""Load benchmark of camnavd (not a test): N phone clients at the same time, each sending the
rendered demo walks' frames over its own WebSocket session at a fixed rate, against the demo
building's cameras (file: sources at their 2 fps). For each N: updates per second, update
latency (frame sent to update received, as the client sees it) median and 95th percentile,
frames the server dropped, errors. The answer is the largest N whose p95 stays within the
target with no errors.

  bench/load_bench.py CAMNAVD RENDER_DIR [--fps 5] [--seconds 20] [--target-ms 150] [--max 16]
"""
import argparse, json, os, subprocess, sys, threading, time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "integration"))
from wsclient import WebSocket  # noqa: E402
from daemon import start_camnavd  # noqa: E402


def client(port, frames, intrinsics, fps, seconds, out, offset):
    ws = WebSocket("127.0.0.1", port, timeout=30, zero_mask=True)
    ws.send_json({"type": "hello", "intrinsics": intrinsics, "to": "Room 209"})
    ws.recv_json()
    sent = {}
    lat, errors, dropped = [], [], [0]
    done = threading.Event()

    def reader():
        try:
            while not done.is_set():
                m = ws.recv_json()
                if m["type"] == "update":
                    t = sent.pop(int(m["t"] * 1000 + 0.5), None)
                    if t is not None:
                        lat.append((time.time() - t) * 1000)
                    dropped[0] += m["dropped"]
                elif m["type"] == "error":
                    errors.append(m["code"])
        except Exception:
            pass
    th = threading.Thread(target=reader, daemon=True)
    th.start()
    t0 = time.time()
    i = 0
    while time.time() - t0 < seconds:
        due = t0 + i / fps
        if due > time.time():
            time.sleep(due - time.time())
        gravity, jpeg = frames[(offset + i) % len(frames)]
        stamp = i * 10  # ms, unique per frame
        sent[stamp] = time.time()
        ws.send_frame({"t": stamp, "gravity": gravity}, jpeg)
        i += 1
    time.sleep(1.0)
    done.set()
    ws.close()
    out.append({"sent": i, "latencies": lat, "errors": errors, "dropped": dropped[0]})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("camnavd")
    ap.add_argument("render")
    ap.add_argument("--fps", type=float, default=5.0)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--target-ms", type=float, default=150.0)
    ap.add_argument("--max", type=int, default=16)
    a = ap.parse_args()
    manifest = json.load(open(os.path.join(a.render, "manifest.json")))
    frames = []
    for seq in manifest["sequences"]:
        if seq["kind"] != "walk":
            continue
        for line in open(os.path.join(a.render, seq["sensors"])):
            s = json.loads(line)
            frames.append((s["gravity"], open(os.path.join(a.render, seq["frames"] % s["frame"]), "rb").read()))
    intrinsics = json.load(open(os.path.join(a.render, "phone", "intrinsics.json")))
    proc, port = start_camnavd(a.camnavd, "--building", os.path.join(a.render, "building.json"),
                               stderr=subprocess.DEVNULL)
    time.sleep(3)  # cameras online
    best = 0
    print("%4s %10s %9s %9s %8s %7s" % ("N", "updates/s", "p50 ms", "p95 ms", "dropped", "errors"))
    try:
        n = 1
        while n <= a.max:
            out = []
            threads = [threading.Thread(target=client, args=(port, frames, intrinsics, a.fps, a.seconds, out, k * 37))
                       for k in range(n)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            lat = sorted(x for o in out for x in o["latencies"])
            errors = sum(len(o["errors"]) for o in out)
            dropped = sum(o["dropped"] for o in out)
            p50 = lat[len(lat) // 2] if lat else float("inf")
            p95 = lat[int(len(lat) * 0.95)] if lat else float("inf")
            print("%4d %10.1f %9.0f %9.0f %8d %7d" % (n, len(lat) / a.seconds, p50, p95, dropped, errors), flush=True)
            if p95 <= a.target_ms and errors == 0:
                best = n
            else:
                break
            n = n + 1 if n < 4 else n + 2
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    print("largest N with p95 <= %.0f ms and no errors at %.0f fps each: %d" % (a.target_ms, a.fps, best))


if __name__ == "__main__":
    main()
