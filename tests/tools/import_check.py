#!/usr/bin/env python3
"""Do BVH files made by motiondb import into the tools studios use with the same skeleton and
motion? (issue #7, "Works with the tools studios already use")

  import_check.py --tool blender|threejs [--work-dir DIR]

Starts a real motiondbd, uploads corpus clips with the Python client (client/python), downloads
three of them (a Bandai, a Mixamo and a Xia clip) and makes two blends on the server (Xia
angry -> depressed, Bandai walk -> run). Each of the five BVH files is read by the engine
(build/bin/fk_dump: forward kinematics) and imported by the tool:
  blender   Debian's `blender`, headless, with its own importer (tests/tools/blender/bvh_dump.py)
  threejs   npm `three`'s BVHLoader under Node (tests/tools/threejs/bvh_dump.mjs; `npm ci` into
            the work dir when its node_modules is missing)
and must give the same joints (names, order), the same frame count and, at six sampled frames
(the first, the blend window t1, t0, mid, t2, the last; or first, thirds, last), world joint
positions within 1e-3 (file units) of the engine's.

three.js adds each joint's OFFSET to its position channel values, where docs/method.md §1 (and
Blender) let the values replace the OFFSET. On files whose joints carry position channels and a
non-zero OFFSET on that axis (the Bandai clips: every joint), three.js's raw positions therefore
differ; they are printed, and the check requires that three.js with the OFFSET taken back out of
those keyframes matches. On the other files three.js's raw positions must match.

Environment as for tests/python (MOTIONDB_BIN_DIR, MOTIONDB_CORPUS, PYTHONPATH=build/python).
Exit 0 pass, 1 fail, 77 (ctest: skipped) when the tool, Node/npm or the network, grpc or the
corpus is missing.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "python"))
from daemon import Daemon, environment  # noqa: E402

TOLERANCE = 1e-3
SKIP = 77


def skip(why):
    print("SKIPPED: " + why)
    sys.exit(SKIP)


def make_files(env, out_dir):
    """Downloads and blends through the service; returns [(label, path, frames to sample)]."""
    import motiondb
    corpus = env["corpus"]
    sources = {
        "bandai_walk": "labelled/bandai-namco-1/dataset-1_walk_angry_001.bvh",
        "bandai_run": "labelled/bandai-namco-1/dataset-1_run_angry_001.bvh",
        "mixamo": "variety/mixamo_55joint_zyx.bvh",
        "xia_angry": "variety/xia_angry_13_000.bvh",
        "xia_depressed": "variety/xia_depressed_13_000.bvh",
    }
    files = []
    with tempfile.TemporaryDirectory(prefix="motiondb_import_check_") as dbdir:
        daemon = Daemon(env["bin_dir"], dbdir)
        try:
            with motiondb.Client(daemon.address, timeout=60) as db:
                ids = {k: db.upload(os.path.join(corpus, v)).id for k, v in sources.items()}
                for label in ("bandai_walk", "mixamo", "xia_angry"):
                    path = os.path.join(out_dir, "download_%s.bvh" % label)
                    db.download(ids[label], path)
                    files.append(("download " + sources[label], path, None))
                for label, a, b, cut_a, cut_b in (("xia_angry_to_depressed", "xia_angry",
                                                   "xia_depressed", 70, 40),
                                                  ("bandai_walk_to_run", "bandai_walk",
                                                   "bandai_run", 60, 10)):
                    out = db.blend(ids[a], ids[b], cut_a=cut_a, cut_b=cut_b, store=True,
                                   store_name=label)
                    path = os.path.join(out_dir, "blend_%s.bvh" % label)
                    db.download(out.stored_clip_id, path)
                    with open(path, "rb") as f:
                        if f.read() != bytes(out):
                            raise AssertionError("stored blend %s differs from the returned bytes"
                                                 % label)
                    mid = (out.t0 + out.t2) // 2
                    files.append(("blend " + label, path,
                                  [0, out.t1, out.t0, mid, out.t2, out.frames - 1]))
        finally:
            code = daemon.stop()
        if code != 0:
            raise AssertionError("motiondbd exited with %s" % code)
    return files


def fk_dump(env, path, frames):
    cmd = [os.path.join(env["bin_dir"], "fk_dump"), path] + [str(f) for f in frames or []]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    fk_path = path + ".fk.json"
    with open(fk_path, "w") as f:
        f.write(text)
    return json.loads(text), fk_path


def max_error(engine_sample, tool_positions):
    worst, where = 0.0, None
    for j, (a, b) in enumerate(zip(engine_sample["joints"], tool_positions)):
        for k in range(3):
            d = abs(a[k] - b[k])
            if d > worst:
                worst, where = d, j
    return worst, where


def prepare_threejs(work_dir):
    if not shutil.which("node") or not shutil.which("npm"):
        skip("node or npm not found; install nodejs and npm to run the three.js check")
    src = os.path.join(HERE, "threejs")
    os.makedirs(work_dir, exist_ok=True)
    for name in ("package.json", "package-lock.json", "bvh_dump.mjs"):
        shutil.copyfile(os.path.join(src, name), os.path.join(work_dir, name))
    if not os.path.isfile(os.path.join(work_dir, "node_modules", "three", "package.json")):
        r = subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=work_dir,
                           capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            skip("npm ci failed (no network?): " + (r.stderr.strip().splitlines() or [""])[-1])
    return work_dir


def run_threejs(work_dir, pairs):
    args = [x for pair in pairs for x in pair]
    r = subprocess.run(["node", os.path.join(work_dir, "bvh_dump.mjs")] + args,
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        raise AssertionError("three.js: " + r.stderr)
    return json.loads(r.stdout)


def run_blender(files_dir, pairs):
    """One Blender start for every file (it takes seconds to start)."""
    out = os.path.join(files_dir, "blender.json")
    args = [x for pair in pairs for x in pair]
    r = subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "--python",
                        os.path.join(HERE, "blender", "bvh_dump.py"), "--", out] + args,
                       capture_output=True, text=True, timeout=600)
    if r.returncode != 0 or not os.path.exists(out):
        raise AssertionError("blender: exit %d\n%s\n%s" % (r.returncode, r.stdout, r.stderr))
    with open(out) as f:
        return json.load(f)


def compare(tool, label, path, fk, got):
    """Prints one line for the file (and its failures); True when it matches."""
    failures = []
    names = fk["joints"]
    if tool == "blender":
        # Blender caps bone names at 63 bytes.
        expect = [n.encode()[:63].decode("utf-8", "ignore") for n in names]
        if got["bones"] != expect:
            failures.append("bones differ: %s vs %s" % (got["bones"][:5], expect[:5]))
        if abs(got["fps"] - 1.0 / fk["frame_time"]) > 1e-3 * got["fps"]:
            failures.append("fps %.6f, engine 1/frame_time %.6f"
                            % (got["fps"], 1.0 / fk["frame_time"]))
        errors = [max_error(s, g["joints"]) for s, g in zip(fk["samples"], got["samples"])]
        worst = max(e[0] for e in errors)
        summary = "worst %.2e" % worst
        if worst > TOLERANCE:
            j = max(errors)[1]
            failures.append("world positions differ by %.3e (joint %s)" % (worst, names[j]))
    else:
        if got["bones"] != names:
            failures.append("bones differ: %s vs %s" % (got["bones"][:5], names[:5]))
        if got["end_sites"] != len(fk["end_sites"]):
            failures.append("%d End Sites, engine %d" % (got["end_sites"], len(fk["end_sites"])))
        # Keyframe times are float32 in three.js: compare to 1e-6 relative.
        if abs(got["frame_time"] - fk["frame_time"]) > 1e-6 * fk["frame_time"]:
            failures.append("frame time %r, engine %r" % (got["frame_time"], fk["frame_time"]))
        raw = max(max_error(s, g["raw"])[0] for s, g in zip(fk["samples"], got["samples"]))
        method = max(max_error(s, g["method"])[0] for s, g in zip(fk["samples"], got["samples"]))
        # Does the file have a position channel on an axis whose OFFSET is non-zero?
        with open(path) as f:
            offsets = offsets_of(f.read())
        doubled = any(ax and abs(o) > 0 for axes, off in zip(fk["position_axes"], offsets)
                      for ax, o in zip(axes, off))
        summary = "raw worst %.2e, with METHOD's position convention %.2e%s" % (
            raw, method, " (position channels + non-zero OFFSETs: three.js adds them)"
            if doubled else "")
        if method > TOLERANCE:
            failures.append("world positions differ by %.3e" % method)
        if not doubled and raw > TOLERANCE:
            failures.append("raw world positions differ by %.3e" % raw)
    if len(got["samples"]) != len(fk["samples"]):
        failures.append("%d samples, engine %d" % (len(got["samples"]), len(fk["samples"])))
    if got["frames"] != fk["frames"]:
        failures.append("%d frames, engine %d" % (got["frames"], fk["frames"]))
    status = "FAIL" if failures else "ok  "
    print("%s %-58s joints %3d frames %4d at %s: %s" % (
        status, label, len(names), fk["frames"], [s["frame"] for s in fk["samples"]], summary))
    for f in failures:
        print("       " + f)
    return not failures


def offsets_of(text):
    """The OFFSET of every ROOT/JOINT in file order (End Sites skipped), for the three.js note."""
    out, tokens, end_site = [], text.split(), False
    for i, tok in enumerate(tokens):
        if tok == "MOTION":
            break
        if tok == "End":
            end_site = True
        elif tok in ("ROOT", "JOINT"):
            end_site = False
        elif tok == "OFFSET":
            if not end_site:
                out.append([float(v) for v in tokens[i + 1:i + 4]])
            end_site = False
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", choices=("blender", "threejs"), required=True)
    ap.add_argument("--work-dir", default="", help="for node_modules (three.js); kept between runs")
    args = ap.parse_args()
    env = environment()
    if args.tool == "blender" and not shutil.which("blender"):
        skip("blender not found; `apt-get install blender` (or scripts/install-deps.sh "
             "--with-tools) to run the Blender check")
    try:
        import motiondb  # noqa: F401
    except ImportError as e:
        skip("cannot import motiondb/grpc (%s)" % e)
    if not os.path.isdir(os.path.join(env["corpus"], "labelled")):
        skip("corpus not found at %s" % env["corpus"])
    if not os.path.exists(os.path.join(env["bin_dir"], "fk_dump")):
        print("FAIL: %s/fk_dump is missing (build the target fk_dump)" % env["bin_dir"])
        return 1
    work_dir = args.work_dir or tempfile.mkdtemp(prefix="motiondb_%s_" % args.tool)
    if args.tool == "threejs":
        prepare_threejs(work_dir)
    start = time.time()
    with tempfile.TemporaryDirectory(prefix="motiondb_%s_files_" % args.tool) as files_dir:
        files = make_files(env, files_dir)
        fks = [fk_dump(env, path, frames) for _, path, frames in files]
        pairs = [(path, fk_path) for (_, path, _), (_, fk_path) in zip(files, fks)]
        got = (run_blender(files_dir, pairs) if args.tool == "blender"
               else run_threejs(work_dir, pairs))
        ok = [compare(args.tool, label, path, fk, g)
              for (label, path, _), (fk, _), g in zip(files, fks, got)]
    print("%s: %d of %d files match (%.1f s)" % (args.tool, sum(ok), len(ok), time.time() - start))
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
