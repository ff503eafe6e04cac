"""Starting camnavd for the end-to-end tests and the benchmarks."""
import json, subprocess, threading, time


def start_camnavd(camnavd, *args, logs=None, timeout=20.0, stderr=subprocess.PIPE):
    """Starts `camnavd --listen 127.0.0.1:0 ARGS...` and returns (process, port) once it says it
    is listening. Its log (stdout, JSON lines) keeps being read, into `logs` when given, so that
    it never blocks on a full pipe. SystemExit with its stderr when it does not start."""
    proc = subprocess.Popen([camnavd, "--listen", "127.0.0.1:0", *args],
                            stdout=subprocess.PIPE, stderr=stderr, text=True)
    deadline = time.time() + timeout
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        if logs is not None:
            logs.append(line)
        entry = json.loads(line)
        if entry.get("msg") == "listening":
            def drain():
                for rest in iter(proc.stdout.readline, ""):
                    if logs is not None:
                        logs.append(rest)
            threading.Thread(target=drain, daemon=True).start()
            return proc, entry["port"]
    proc.kill()
    raise SystemExit("camnavd did not start: " + (proc.stderr.read() if proc.stderr else ""))
