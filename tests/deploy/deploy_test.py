#!/usr/bin/env python3
"""deploy/ checked as far as a machine without Docker or Kubernetes allows.

  deploy_test.py --source PROJECT_DIR --bin-dir BUILD/bin

- systemd: `systemd-analyze verify` passes on deploy/systemd/motiondbd.service with no
  warning (ExecStart pointed at the built motiondbd, since verify checks the binary exists);
  the hardening options are set; skipped with a message when systemd-analyze is absent.
- Kubernetes: every manifest parses (python3-yaml); the Deployment's gRPC liveness/readiness/
  startup probes and container ports match the ConfigMap's listen and metrics_listen ports, the
  readiness probe asks about the service the daemon marks SERVING, the Service targets those
  ports, the PVC is mounted where the config's database lives, the ConfigMap is mounted where
  --config points, and the ConfigMap holds the same settings as the image's config file.
- Config: deploy/config/*.json and the ConfigMap's file each start the real motiondbd (on a
  loopback port 0 and a scratch database: flags override those two keys) until its health is
  SERVING via `motiondb health`, with their log format applied; a file with an unknown key is
  refused with exit 2 (so the check can fail).
- Docker: the build stage runs scripts/install-deps.sh and the README's cmake commands, the
  runtime stage runs as a non-root user with a HEALTHCHECK through `motiondb health`, its ports
  match the container config, and every shared library the built binaries load comes from a
  package the runtime stage installs (or one of their dependencies, or the base image's
  required packages), per dpkg/apt-cache on this Debian machine.
Exit 0 all passed (skips are printed), 1 a failure (each one printed).
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)
    return cond


def strip_json_comments(text):
    """JSON with // and /* */ comments (as server/config.cc accepts) to plain JSON."""
    out, i, n, in_str = [], 0, len(text), False
    while i < n:
        c = text[i]
        if in_str:
            out.append(c)
            if c == "\\" and i + 1 < n:
                out.append(text[i + 1])
                i += 1
            elif c == '"':
                in_str = False
        elif c == '"':
            in_str = True
            out.append(c)
        elif text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
            continue
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            i = n if end < 0 else end + 2
            continue
        else:
            out.append(c)
        i += 1
    return json.loads("".join(out))


def port_of(address):
    return int(address.rsplit(":", 1)[1])


# ---------------------------------------------------------------------------- systemd
def check_systemd(src, bindir, tmp):
    unit_path = os.path.join(src, "deploy/systemd/motiondbd.service")
    unit = open(unit_path).read()
    for key in ["ProtectSystem=strict", "NoNewPrivileges=yes", "PrivateTmp=yes",
                "StateDirectory=motiondb", "ProtectHome=yes", "CapabilityBoundingSet=",
                "RestrictAddressFamilies=", "SystemCallFilter=@system-service",
                "KillSignal=SIGTERM"]:
        check(re.search("^" + re.escape(key), unit, re.M), "unit sets " + key)
    m = re.search(r"^ExecStart=(\S+)(.*)$", unit, re.M)
    if not check(m, "unit has ExecStart"):
        return
    check("--db /var/lib/motiondb/" in m.group(2), "ExecStart's --db is in the StateDirectory")
    analyze = shutil.which("systemd-analyze")
    if not analyze:
        print("SKIP: systemd-analyze not installed; the unit was not verified")
        return
    # verify checks that ExecStart's binary exists: point it at the one just built.
    copy = os.path.join(tmp, "motiondbd.service")
    with open(copy, "w") as f:
        f.write(unit.replace(m.group(1), os.path.join(bindir, "motiondbd"), 1))
    r = subprocess.run([analyze, "verify", copy], capture_output=True, text=True, timeout=30)
    # Outside a systemd-booted machine verify may print notes about the bus; anything naming
    # our unit is a real complaint.
    complaints = [l for l in (r.stdout + r.stderr).splitlines() if "motiondbd.service" in l]
    check(r.returncode == 0 and not complaints,
          "systemd-analyze verify: rc %d %s" % (r.returncode, complaints))
    # The same verify must catch a typo (so this check can fail).
    with open(copy, "w") as f:
        f.write(unit.replace("NoNewPrivileges=yes", "NoNewPrivilegez=yes"))
    r = subprocess.run([analyze, "verify", copy], capture_output=True, text=True, timeout=30)
    check("NoNewPrivilegez" in r.stdout + r.stderr, "systemd-analyze verify reports a typo")
    print("ok: systemd unit" if not FAILURES else "checked: systemd unit")


# ------------------------------------------------------------------------- kubernetes
def check_k8s(src):
    import yaml  # python3-yaml

    docs = {}
    kdir = os.path.join(src, "deploy/k8s")
    for name in sorted(os.listdir(kdir)):
        if not name.endswith(".yaml"):
            continue
        with open(os.path.join(kdir, name)) as f:
            for doc in yaml.safe_load_all(f):
                if doc is None:
                    continue
                check("apiVersion" in doc and "kind" in doc and "metadata" in doc,
                      name + ": has apiVersion, kind, metadata")
                docs[doc["kind"]] = doc
    for kind in ["Deployment", "Service", "PersistentVolumeClaim", "ConfigMap"]:
        if not check(kind in docs, "k8s has a " + kind):
            return None
    cm_name, cm_text = next(iter(docs["ConfigMap"]["data"].items()))
    cfg = strip_json_comments(cm_text)
    container_cfg = strip_json_comments(
        open(os.path.join(src, "deploy/config/motiondbd.container.json")).read())
    check(cfg == container_cfg, "ConfigMap settings equal deploy/config/motiondbd.container.json")
    grpc_port, metrics_port = port_of(cfg["listen"]), port_of(cfg["metrics_listen"])

    dep = docs["Deployment"]
    check(dep["spec"]["replicas"] == 1, "Deployment: one replica (SQLite has one writer)")
    check(dep["spec"]["strategy"]["type"] == "Recreate", "Deployment: Recreate strategy")
    pod = dep["spec"]["template"]["spec"]
    check(dep["spec"]["selector"]["matchLabels"].items() <=
          dep["spec"]["template"]["metadata"]["labels"].items(), "selector matches pod labels")
    check(pod["securityContext"]["runAsNonRoot"] is True, "pod runs as non-root")
    (c,) = pod["containers"]
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    check(ports.get("grpc") == grpc_port, "container port grpc = config listen port")
    check(ports.get("metrics") == metrics_port, "container port metrics = config metrics port")
    for probe in ["livenessProbe", "readinessProbe", "startupProbe"]:
        p = c.get(probe, {})
        check("grpc" in p and p["grpc"].get("port") == grpc_port,
              probe + " is a gRPC probe on the listen port")
    check(c["readinessProbe"]["grpc"].get("service") == "motiondb.v1.MotionDb",
          "readiness asks about motiondb.v1.MotionDb (marked SERVING by the daemon)")
    args = c.get("args", [])
    check("--config" in args, "container passes --config")
    config_path = args[args.index("--config") + 1] if "--config" in args else ""
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    volumes = {v["name"]: v for v in pod["volumes"]}
    data = [n for n, v in volumes.items() if "persistentVolumeClaim" in v]
    check(len(data) == 1 and volumes[data[0]]["persistentVolumeClaim"]["claimName"] ==
          docs["PersistentVolumeClaim"]["metadata"]["name"], "PVC mounted as a volume")
    if data:
        check(os.path.dirname(cfg["db"]) == mounts.get(data[0]),
              "the database file is on the PVC mount")
    confs = [n for n, v in volumes.items() if "configMap" in v]
    check(len(confs) == 1 and volumes[confs[0]]["configMap"]["name"] ==
          docs["ConfigMap"]["metadata"]["name"], "ConfigMap mounted as a volume")
    if confs:
        check(os.path.join(mounts.get(confs[0], ""), cm_name) == config_path,
              "--config points at the mounted ConfigMap file")
    svc = docs["Service"]
    check(svc["spec"]["selector"].items() <= dep["spec"]["template"]["metadata"]["labels"].items(),
          "Service selects the pod")
    targets = {p["name"]: p["targetPort"] for p in svc["spec"]["ports"]}
    check(set(targets.values()) <= set(ports) and "grpc" in targets.values(),
          "Service targets the container's named ports")
    print("ok: kubernetes manifests" if not FAILURES else "checked: kubernetes manifests")
    return cm_text


# ---------------------------------------------------------------------------- configs
def start_daemon(bindir, config, tmp, tag):
    db = os.path.join(tmp, tag + ".sqlite")
    log = open(os.path.join(tmp, tag + ".log"), "w+")
    p = subprocess.Popen([os.path.join(bindir, "motiondbd"), "--config", config,
                          "--listen", "127.0.0.1:0", "--db", db,
                          "--metrics-listen", "127.0.0.1:0"],
                         stdout=subprocess.DEVNULL, stderr=log)
    return p, log


def check_config_loads(bindir, config, tmp, tag, expect_json_log):
    p, log = start_daemon(bindir, config, tmp, tag)
    port, deadline = None, time.time() + 15
    try:
        while time.time() < deadline and p.poll() is None:
            log.seek(0)
            text = log.read()
            m = re.search(r'"port":(\d+)|port=(\d+)', text)
            if m:
                port = int(m.group(1) or m.group(2))
                r = subprocess.run([os.path.join(bindir, "motiondb"), "--server",
                                    "127.0.0.1:%d" % port, "health"],
                                   capture_output=True, text=True, timeout=10)
                if r.returncode == 0:
                    break
            time.sleep(0.05)
        else:
            log.seek(0)
            check(False, "%s: daemon did not become SERVING (rc %s): %s"
                  % (tag, p.poll(), log.read()[-2000:]))
            return
        if expect_json_log is not None:
            log.seek(0)
            lines = [l for l in log.read().splitlines() if l.strip()]
            is_json = all(l.startswith("{") for l in lines)
            check(is_json == expect_json_log, "%s: log_format from the file applied" % tag)
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                rc = p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                rc = -9
            check(rc == 0, "%s: SIGTERM exits 0 (got %s)" % (tag, rc))
        log.close()
    print("ok: %s loads in motiondbd" % tag)


def check_configs(src, bindir, tmp, cm_text):
    cdir = os.path.join(src, "deploy/config")
    for name in sorted(os.listdir(cdir)):
        if name.endswith(".json"):
            path = os.path.join(cdir, name)
            fmt = strip_json_comments(open(path).read()).get("log_format", "text")
            check_config_loads(bindir, path, tmp, name, fmt == "json")
    # The example explains every key the daemon has (each key appears in it).
    example = strip_json_comments(open(os.path.join(cdir, "motiondbd.example.json")).read())
    flags = subprocess.run([os.path.join(bindir, "motiondbd"), "--help"], capture_output=True,
                           text=True, timeout=10).stdout
    # main.cc: one flag per key, its help naming "env MOTIONDB_<key>".
    keys = set(k.lower() for k in re.findall(r"env MOTIONDB_([A-Za-z_]+)\)", flags))
    check(keys and keys == set(example), "example config has every setting: missing %s, extra %s"
          % (sorted(keys - set(example)), sorted(set(example) - keys)))
    # The upload idle timeout is on by default and explained (docs/security.md "Timeouts").
    check(example.get("upload_idle_timeout_seconds", 0) > 0,
          "example config closes idle upload streams (upload_idle_timeout_seconds > 0)")
    if cm_text is not None:
        path = os.path.join(tmp, "configmap.json")
        with open(path, "w") as f:
            f.write(cm_text)
        check_config_loads(bindir, path, tmp, "k8s ConfigMap", True)
    # A typo is refused (exit 2, naming the key): the loading check above can fail.
    bad = os.path.join(tmp, "bad.json")
    with open(bad, "w") as f:
        f.write('// comment\n{ "listen": "127.0.0.1:0", "max_frame": 5 }\n')
    r = subprocess.run([os.path.join(bindir, "motiondbd"), "--config", bad, "--db",
                        os.path.join(tmp, "bad.sqlite")], capture_output=True, text=True,
                       timeout=10)
    check(r.returncode == 2 and "max_frame" in r.stderr,
          "a config with an unknown key exits 2 naming it (rc %d: %s)" % (r.returncode, r.stderr))


# ----------------------------------------------------------------------------- docker
def stage_text(dockerfile, stage):
    parts = re.split(r"^FROM ", dockerfile, flags=re.M)[1:]
    for p in parts:
        if re.match(r"\S+ AS %s\b" % stage, p):
            return "FROM " + p
    return ""


def logical_lines(text):
    return re.sub(r"\\\n", " ", text).splitlines()


def check_docker(src, bindir):
    df = open(os.path.join(src, "deploy/Dockerfile")).read()
    readme = open(os.path.join(src, "README.md")).read()
    build, runtime = stage_text(df, "build"), stage_text(df, "runtime")
    check(build.startswith("FROM debian:bookworm "), "build stage is debian:bookworm")
    check(re.match(r"FROM debian:bookworm(-slim)? ", runtime), "runtime stage is bookworm")
    runs = [l for l in logical_lines(build) if l.startswith("RUN ")]
    check(any("scripts/install-deps.sh" in r for r in runs),
          "build stage runs scripts/install-deps.sh")
    check("scripts/install-deps.sh" in readme, "README names scripts/install-deps.sh")
    # The README's plain build: cmake -S . -B build && cmake --build build.
    m = re.search(r"`(cmake -S \. -B build)[^`]*&& (cmake --build build)`", readme)
    if check(m, "README states the plain cmake build"):
        for cmd in m.groups():
            check(any(cmd in r for r in runs), "build stage runs '%s'" % cmd)
    check(re.search(r"^USER (?!root|0)\S+", runtime, re.M), "runtime runs as a non-root USER")
    hc = re.search(r"^HEALTHCHECK .*CMD (.*)$", "\n".join(logical_lines(runtime)), re.M)
    check(hc and "motiondb" in hc.group(1) and "health" in hc.group(1),
          "HEALTHCHECK asks the gRPC health service via `motiondb health`")
    for copy in re.findall(r"^COPY (?!--from)(\S+) ", runtime, re.M):
        check(os.path.exists(os.path.join(src, copy)), "COPY source %s exists" % copy)
    container_cfg = strip_json_comments(
        open(os.path.join(src, "deploy/config/motiondbd.container.json")).read())
    exposed = set(int(p) for p in re.findall(r"\d+", " ".join(
        re.findall(r"^EXPOSE (.*)$", runtime, re.M))))
    check(exposed == {port_of(container_cfg["listen"]), port_of(container_cfg["metrics_listen"])},
          "EXPOSE matches the container config's ports")

    # Runtime libraries: every library the binaries load is packaged in the runtime stage.
    install = " ".join(l for l in logical_lines(runtime) if "apt-get install" in l)
    listed = set(re.findall(r"\b(lib[a-z0-9.+-]+|fonts-[a-z-]+|ca-certificates)\b",
                            install.split("install", 1)[1]))
    if not (shutil.which("ldd") and shutil.which("dpkg-query")):
        print("SKIP: ldd/dpkg-query missing; runtime libraries not checked")
        return
    # The dependency closure of the listed packages, from this machine's dpkg database (one
    # query; apt-cache depends --recurse takes 15 s here).
    table = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Pre-Depends}, ${Depends}\n"],
                           capture_output=True, text=True, timeout=30).stdout
    deps = {}
    for line in table.splitlines():
        name, _, rest = line.partition("\t")
        deps[name] = [alt.strip().split(" ")[0].split(":")[0]
                      for item in rest.split(",") for alt in item.split("|") if alt.strip()]
    unknown = sorted(p for p in listed if p not in deps)
    if unknown:  # not installed here: at least a bookworm package of that name must exist
        r = subprocess.run(["apt-cache", "show", "--no-all-versions"] + unknown,
                           capture_output=True, text=True, timeout=30)
        found = set(re.findall(r"^Package: (\S+)", r.stdout, re.M))
        for p in unknown:
            check(p in found, "runtime package %s exists in the archive" % p)
    provided, todo = set(), list(listed)
    while todo:
        p = todo.pop()
        if p in provided:
            continue
        provided.add(p)
        todo.extend(deps.get(p, []))
    libs = set()
    for binary in ["motiondbd", "motiondb"]:
        out = subprocess.run(["ldd", os.path.join(bindir, binary)], capture_output=True,
                             text=True, timeout=10).stdout
        libs |= set(re.findall(r"=> (/\S+)", out))
    essential = {"libc6", "libgcc-s1", "libstdc++6", "zlib1g", "libzstd1", "liblzma5",
                 "libbz2-1.0", "libcrypt1", "libsystemd0", "libgcrypt20", "libgpg-error0",
                 "liblz4-1", "libcap2", "libselinux1", "libpcre2-8-0"}
    # dpkg -S on every path at once; /usr-merged paths may be listed under /lib.
    paths = sorted(libs)
    query = paths + [os.path.realpath(l) for l in paths]
    query += [re.sub(r"^/usr/lib/", "/lib/", q) for q in query]
    owners = {}
    out = subprocess.run(["dpkg", "-S"] + sorted(set(query)), capture_output=True, text=True,
                         timeout=30).stdout
    for line in out.splitlines():
        pkg, _, path = line.partition(": ")
        owners[path.strip()] = pkg.split(":")[0].split(",")[0].strip()
    for lib in paths:
        cands = [lib, os.path.realpath(lib)]
        cands += [re.sub(r"^/usr/lib/", "/lib/", c) for c in cands]
        pkg = next((owners[c] for c in cands if c in owners), "?")
        check(pkg in provided or pkg in essential,
              "runtime stage provides %s (package %s)" % (lib, pkg))
    print("%s: Dockerfile (%d shared libraries)" % ("ok" if not FAILURES else "checked", len(libs)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--bin-dir", required=True)
    a = ap.parse_args()
    a.source, a.bin_dir = os.path.abspath(a.source), os.path.abspath(a.bin_dir)
    for binary in ["motiondbd", "motiondb"]:
        if not os.access(os.path.join(a.bin_dir, binary), os.X_OK):
            print("FAIL: %s not built in %s" % (binary, a.bin_dir))
            return 1
    tmp = tempfile.mkdtemp(prefix="motiondb_deploy_")
    try:
        check_systemd(a.source, a.bin_dir, tmp)
        try:
            import yaml  # noqa: F401
            cm_text = check_k8s(a.source)
        except ImportError:
            if os.environ.get("MOTIONDB_REQUIRE_TOOLS") == "1":
                raise SystemExit("FAIL: python3-yaml not installed (MOTIONDB_REQUIRE_TOOLS=1)")
            print("SKIP: python3-yaml not installed; k8s manifests not parsed")
            cm_text = None
        check_configs(a.source, a.bin_dir, tmp, cm_text)
        check_docker(a.source, a.bin_dir)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILURES:
        print("%d failure(s)" % len(FAILURES))
        return 1
    print("all deploy checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
