#!/usr/bin/python3
"""The container files against the project, since Docker cannot run here: docker/Dockerfile
and the compose files must name paths, stages, ports, volumes, options and commands that exist,
build with the project's own scripts from Debian images only, and run as a non-root numeric user
with no build tools in the runtime stage. And the runtime stage's packages (install-deps
--runtime, with their dependencies) must provide every shared library the built camnavd and
camnav load (ldd), so the image runs what the build stage made.
  docker_test.py SRC CAMNAVD CAMNAV"""
import json, os, re, shlex, subprocess, sys, tempfile
import yaml
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import Checks  # noqa: E402

SRC, CAMNAVD, CAMNAV = sys.argv[1:4]
check = Checks()


def dockerfile_stages(path):
    """[(name, base, [(instruction, args)])], continuation lines joined, comments dropped."""
    lines, joined = open(path).read().splitlines(), []
    buf = ""
    for line in lines:
        if not buf and (not line.strip() or line.lstrip().startswith("#")):
            continue
        buf += line.rstrip("\\").rstrip() + " " if line.endswith("\\") else line
        if not line.endswith("\\"):
            joined.append(buf.strip())
            buf = ""
    stages = []
    for line in joined:
        instr, _, args = line.partition(" ")
        instr = instr.upper()
        if instr == "FROM":
            parts = args.split()
            stages.append((parts[2] if len(parts) > 2 and parts[1].upper() == "AS" else None,
                           parts[0], []))
        else:
            stages[-1][2].append((instr, args.strip()))
    return stages


def exec_form(args):
    return json.loads(args) if args.startswith("[") else shlex.split(args)


help_text = subprocess.run([CAMNAVD, "--help"], capture_output=True, text=True).stdout
options = set(re.findall(r"(--[a-z][a-z0-9-]+)", help_text))
check("--healthcheck" in options, "camnavd has --healthcheck")


def check_camnavd_args(args, where):
    for a in args:
        if a.startswith("--"):
            check(a in options, "%s: camnavd has the option %s" % (where, a))


deps_text = open(os.path.join(SRC, "scripts", "install-deps")).read()
stages = dockerfile_stages(os.path.join(SRC, "docker", "Dockerfile"))
names = [s[0] for s in stages if s[0]]
check(all(base in ("debian:12-slim", "debian:bookworm-slim") or base in names
          for _, base, _ in stages), "every stage starts from Debian 12 or an earlier stage")
check(stages[-1][1] == "camnavd" and not stages[-1][2], "the default target is the camnavd stage")
stage = {s[0]: s for s in stages if s[0]}

for name, base, instrs in stages:
    where = "stage %s" % (name or "default")
    copied = set()
    for instr, args in instrs:
        if instr == "COPY":
            parts = args.split()
            source_stage = next((p.split("=", 1)[1] for p in parts if p.startswith("--from=")), None)
            paths = [p for p in parts if not p.startswith("--")]
            for src in paths[:-1]:
                if source_stage:
                    check(source_stage in names, "%s: COPY --from=%s names a stage" % (where, source_stage))
                else:
                    check(os.path.exists(os.path.join(SRC, src)), "%s: COPY %s exists in the repository" % (where, src))
            copied.add(paths[-1].rstrip("/"))
        if instr == "RUN":
            for script in re.findall(r"(/(?:src|tmp)/(?:scripts/)?[\w.-]+)", args):
                leaf = os.path.basename(script)
                if leaf in ("install-deps", "build"):
                    check(os.path.exists(os.path.join(SRC, "scripts", leaf)), "%s: RUN uses scripts/%s" % (where, leaf))
            check("apt-get" not in args and "curl" not in args and "wget" not in args,
                  "%s: packages only through install-deps, nothing downloaded" % where)
            modes = re.findall(r"case \"\$mode\" in|^\s+(--[a-z]+)\)", deps_text, re.M)
            for mode in re.findall(r"(?:^|&&)\s*\S*install-deps(?: (--[a-z]+))?", args):
                check(mode in modes, "%s: install-deps %s is one of its modes %s" %
                      (where, mode, [m for m in modes if m]))
    if name == "camnavd":
        run = " ".join(a for i, a in instrs if i == "RUN")
        check("install-deps --runtime" in run and "--build" not in run,
              "camnavd: only the runtime packages (no build tools)")
        user = [a for i, a in instrs if i == "USER"]
        check(user and re.fullmatch(r"[1-9]\d*:[1-9]\d*", user[-1]) is not None,
              "camnavd: a non-root numeric user (%s)" % user)
        volumes = [a for i, a in instrs if i == "VOLUME"]
        check(volumes and set(json.loads(volumes[-1])) == {"/config", "/data"}, "camnavd: /config and /data volumes")
        health = [a for i, a in instrs if i == "HEALTHCHECK"][-1]
        hc = exec_form(health[health.index("CMD") + 3:].strip())
        check(hc[:2] == ["camnavd", "--healthcheck"], "camnavd: HEALTHCHECK runs camnavd --healthcheck")
        check_camnavd_args(hc, "HEALTHCHECK")
        entry = exec_form([a for i, a in instrs if i == "ENTRYPOINT"][-1])
        check(entry[:2] == ["tini", "--"] and entry[2] == "camnavd", "camnavd: tini is PID 1")
        check("tini" in open(os.path.join(SRC, "scripts", "install-deps")).read(), "tini comes from install-deps --runtime")
        expose = [a for i, a in instrs if i == "EXPOSE"][-1]
        hc_port = hc[hc.index("--listen") + 1].rsplit(":", 1)[1]
        check(expose == hc_port, "camnavd: the healthcheck probes the exposed port")
        for cname, cstage in (("camnavd", stage["camnavd"]), ("demo", stage["demo"])):
            cmd = exec_form([a for i, a in cstage[2] if i == "CMD"][-1])
            check_camnavd_args(cmd, "%s CMD" % cname)
            check(cmd[cmd.index("--listen") + 1].rsplit(":", 1)[1] == expose, "%s: CMD listens on the exposed port" % cname)
            own = {p for i, a in stage["camnavd"][2] if i == "COPY" for p in [a.split()[-1].rstrip("/")]}
            own |= {p for i, a in cstage[2] if i == "COPY" for p in [a.split()[-1].rstrip("/")]}
            for flag in ("--web-root", "--vocabulary", "--demo-walks", "--building"):
                if flag in cmd:
                    path = cmd[cmd.index(flag) + 1]
                    check(path.startswith("/config/") or any(path == d or path.startswith(d + "/") for d in own),
                          "%s: %s %s is copied into the image or comes from /config" % (cname, flag, path))
                    if path.startswith("/usr/share/camnav/"):
                        rel = {"web": "web", "floorplans": "floorplans", "vocabulary": "config/vocabulary"}
                        top = path.split("/")[4]
                        if top in rel:
                            check(os.path.exists(os.path.join(SRC, rel[top], *path.split("/")[5:])),
                                  "%s: %s is in the repository" % (cname, path))

# The demo's cameras: the streams the demo building expects, served on the exposed port.
demo_building = json.load(open(os.path.join(SRC, "floorplans", "demo", "building.json")))
cam_cmd = exec_form([a for i, a in stage["demo-cameras"][2] if i == "CMD"][-1])
served = {a.split("=", 1)[0] for a in cam_cmd if "=" in a}
for cam in demo_building["cameras"]:
    m = re.fullmatch(r"rtsp://127\.0\.0\.1:(\d+)/([\w-]+)", cam["source"])
    check(m is not None and m.group(2) in served and m.group(1) == cam_cmd[cam_cmd.index("--port") + 1],
          "demo-cameras serves %s at the address the demo building gives it" % cam["id"])
check(os.access(os.path.join(SRC, "scripts", "rtsp-serve"), os.X_OK), "scripts/rtsp-serve is executable")

# Compose files.
for fname in ("compose.yaml", "compose.building.yaml"):
    doc = yaml.safe_load(open(os.path.join(SRC, "docker", fname)))
    for sname, svc in doc["services"].items():
        b = svc.get("build", {})
        check(b.get("dockerfile") == "docker/Dockerfile" and b.get("context") == "..",
              "%s/%s builds docker/Dockerfile from the repository root" % (fname, sname))
        check(b.get("target") in names, "%s/%s: target %s is a stage" % (fname, sname, b.get("target")))
        if "command" in svc:
            check_camnavd_args(svc["command"], "%s/%s command" % (fname, sname))
        if "healthcheck" in svc:
            check_camnavd_args(svc["healthcheck"]["test"][1:], "%s/%s healthcheck" % (fname, sname))
        for v in svc.get("volumes", []):
            inside = v.split(":")[1]
            check(inside in ("/config", "/data"), "%s/%s mounts a declared volume (%s)" % (fname, sname, inside))
        if "network_mode" in svc:
            other = svc["network_mode"].split(":", 1)[1]
            check(other in doc["services"], "%s/%s shares the network of %s, a service" % (fname, sname, other))
    if fname == "compose.yaml":
        ports = doc["services"]["demo-cameras"]["ports"]
        check(any(p.split(":")[1] == "8080" for p in ports), "compose.yaml publishes camnavd's port 8080")
    else:
        cmd = doc["services"]["camnavd"]["command"]
        port = cmd[cmd.index("--listen") + 1].rsplit(":", 1)[1]
        check(any(p.split(":")[1] == port for p in doc["services"]["camnavd"]["ports"]),
              "compose.building.yaml publishes the port camnavd listens on")
        hc = doc["services"]["camnavd"]["healthcheck"]["test"]
        check(hc[hc.index("--listen") + 1].endswith(":" + port), "its healthcheck probes that port")
        text = open(os.path.join(SRC, "docker", fname)).read()
        for env in doc["services"]["camnavd"]["environment"]:
            check("{%s}" % env in text, "%s is shown as a building-file placeholder" % env)

# The image's build stage builds without the tests (CAMNAV_TESTS=0): that configuration must
# configure with only the build packages' tools (CMake, Ninja), which CI has too.
with tempfile.TemporaryDirectory() as tmp:
    r = subprocess.run(["cmake", "-S", SRC, "-B", tmp, "-G", "Ninja", "-DCAMNAV_BUILD_TESTS=OFF"],
                       capture_output=True, text=True, timeout=240)
    check(r.returncode == 0, "the image's build configuration (no tests) configures: " + r.stderr[-300:])
    r = subprocess.run(["ninja", "-C", tmp, "-t", "targets", "all"], capture_output=True, text=True)
    targets = r.stdout
    check("bin/camnavd" in targets and "bin/camnav:" in targets and "camnav_unit_tests" not in targets,
          "and builds camnavd and camnav, without the test targets")

# The runtime packages provide every library the binaries load.
closure = subprocess.run(["bash", "-c", "source <(sed -n '/^runtime_pkgs=(/,/^)/p' %s); "
                          "apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts "
                          "--no-breaks --no-replaces --no-enhances \"${runtime_pkgs[@]}\"" %
                          shlex.quote(os.path.join(SRC, "scripts", "install-deps"))],
                         capture_output=True, text=True)
provided = {l.strip().split(":")[0] for l in closure.stdout.splitlines() if l and not l.startswith(" ")}
check(len(provided) > 20, "the runtime packages' dependency closure is known (%d packages)" % len(provided))
for binary in (CAMNAVD, CAMNAV):
    libs = re.findall(r"=> (/\S+)", subprocess.run(["ldd", binary], capture_output=True, text=True).stdout)
    # The package of each library (dpkg knows the /usr/lib spelling of merged-/usr paths).
    # (or, for a library chosen by update-alternatives such as BLAS, of the file it points to).
    paths = {lib: "/usr" + lib if lib.startswith("/lib") else lib for lib in libs}
    real = {lib: os.path.realpath(lib) for lib in libs}
    owners = {}
    out = subprocess.run(["dpkg", "-S", *paths.values(), *libs, *real.values()], capture_output=True,
                         text=True).stdout
    for line in out.splitlines():
        pkg, _, path = line.partition(": ")
        owners[path.strip()] = pkg.split(":")[0]
    missing = []
    for lib in libs:
        pkg = owners.get(paths[lib]) or owners.get(lib) or owners.get(real[lib]) or "?"
        if pkg not in provided:
            missing.append("%s (%s)" % (os.path.basename(lib), pkg))
    check(not missing, "%s: every library it loads (%d) comes with the runtime packages%s" %
          (os.path.basename(binary), len(libs), ": missing " + ", ".join(missing) if missing else ""))
check.finish()
