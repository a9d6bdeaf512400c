#!/usr/bin/env python3
"""Peak memory of motiondbd under the upload caps (docs/security.md "Limits").

Starts the real daemon on a scratch SQLite library (or on the PostgreSQL library --db names) and
prints:
  1. the daemon's peak RSS (VmHWM) for one upload at the value cap: FRAMES x CHANNELS (default
     1,000,000 x 60 = 60M values, 414 MB of BVH), and whether it stored; the upload says its
     size (UploadHeader.size_bytes) as the CLI and the Python client do, unless --no-size;
  2. the same for 1,000,000 x 120 (past max_values: refused with RESOURCE_EXHAUSTED at its
     Frames: line), and how long the refusal took after the last byte;
  3. 200 upload streams that each send a header and 4 MB and then go idle: RSS while they are
     open, then after upload_idle_timeout_seconds (the server closes them), and what the
     clients got.

Usage (from the build tree's parent; needs build/bin/motiondbd and build/python):
  flock LOCK python3 benchmarks/upload_memory.py [--build build] [--idle-timeout 10]
  scripts/with-postgres.sh bash -c 'python3 benchmarks/upload_memory.py --db "$MOTIONDB_TEST_POSTGRES"'
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time


def rss_kib(pid, field="VmRSS"):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return -1


def reset_peak(pid):
    with open("/proc/%d/clear_refs" % pid, "w") as f:
        f.write("5")  # resets VmHWM to the current RSS


def make_bvh(frames, channels):
    joints = channels // 6
    lines = ["HIERARCHY", "ROOT J0", "{", "OFFSET 0 0 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for j in range(1, joints):
        lines += ["JOINT J%d" % j, "{", "OFFSET 0 1 0",
                  "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"]
    lines += ["}"] * joints
    lines += ["MOTION", "Frames: %d" % frames, "Frame Time: 0.0083333"]
    head = ("\n".join(lines) + "\n").encode()
    # 16 distinct rows, repeated: every value changes from frame to frame (no cheap encoding).
    rows = []
    for k in range(16):
        rows.append(" ".join("%.2f" % (((c * 7 + k * 13) % 360) - 180.0 + k * 0.01)
                             for c in range(channels)))
    block = ("\n".join(rows) + "\n").encode()
    body = block * (frames // 16) + ("\n".join(rows[: frames % 16]) + "\n").encode() * (
        1 if frames % 16 else 0)
    return head + body


class Daemon:
    def __init__(self, build, scratch, db, extra):
        self.log = os.path.join(scratch, "daemon.log")
        self.proc = subprocess.Popen(
            [os.path.join(build, "bin", "motiondbd"), "--listen", "127.0.0.1:0", "--db",
             db or os.path.join(scratch, "db.sqlite")] + extra,
            stderr=open(self.log, "w"), stdout=subprocess.DEVNULL)
        deadline = time.time() + 30
        self.port = None
        while time.time() < deadline and self.port is None:
            m = re.search(r"port=(\d+)", open(self.log).read())
            if m:
                self.port = int(m.group(1))
            time.sleep(0.05)
        if self.port is None:
            raise SystemExit("motiondbd did not start:\n" + open(self.log).read())

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=60)


def upload(stub, pb, data, declare_size, chunk=1 << 20, timeout=600):
    def requests():
        header = pb.UploadHeader(name="big")
        if declare_size:
            header.size_bytes = len(data)  # as the CLI and the Python client send it
        yield pb.UploadClipRequest(header=header)
        for off in range(0, len(data), chunk):
            yield pb.UploadClipRequest(chunk=data[off:off + chunk])
    return stub.UploadClip(requests(), timeout=timeout)


def make_bvh_from(path, frames):
    """A real clip's hierarchy, its motion rows played again and again to `frames` frames."""
    with open(path, "rb") as f:
        text = f.read().replace(b"\r\n", b"\n")
    at = text.index(b"Frame Time:")
    rows_at = text.index(b"\n", at) + 1
    rows = [r for r in text[rows_at:].split(b"\n") if r.strip()]
    head = re.sub(rb"Frames:\s*\d+", b"Frames: %d" % frames, text[:rows_at])
    block = b"\n".join(rows) + b"\n"
    body = block * (frames // len(rows))
    if frames % len(rows):
        body += b"\n".join(rows[: frames % len(rows)]) + b"\n"
    return head + body


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--python", default="", help="the generated motiondb.v1 package's parent "
                    "(default: BUILD/python)")
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--channels", type=int, default=60)
    ap.add_argument("--from", dest="from_file", default="",
                    help="upload this clip's motion repeated to --frames frames (a real rig, whose "
                    "features keep per-frame tracks) instead of a generated chain; no upload "
                    "past the cap")
    ap.add_argument("--streams", type=int, default=200)
    ap.add_argument("--stream-mb", type=int, default=4)
    ap.add_argument("--idle-timeout", type=int, default=10)
    ap.add_argument("--db", default="", help="a PostgreSQL URI (default: a scratch SQLite file)")
    ap.add_argument("--max-upload-memory-mib", type=int, default=0,
                    help="the daemon's max_upload_memory_bytes, in MiB (default: its default)")
    ap.add_argument("--no-size", action="store_true",
                    help="upload without UploadHeader.size_bytes (as clients that do not say it)")
    ap.add_argument("--streams-only", action="store_true",
                    help="only the streams step (not the two uploads at and past the caps)")
    args = ap.parse_args()
    sys.path.insert(0, args.python or os.path.join(args.build, "python"))
    import grpc
    from motiondb.v1 import motiondb_pb2 as pb
    from motiondb.v1 import motiondb_pb2_grpc as pb_grpc

    with tempfile.TemporaryDirectory(prefix="motiondb_upload_memory_") as scratch:
        flags = ["--upload-idle-timeout-seconds", str(args.idle_timeout)]
        if args.max_upload_memory_mib:
            flags += ["--max-upload-memory-bytes", str(args.max_upload_memory_mib << 20)]
        d = Daemon(args.build, scratch, args.db, flags)
        opts = [("grpc.max_send_message_length", 64 << 20),
                ("grpc.max_receive_message_length", 64 << 20)]
        channel = grpc.insecure_channel("127.0.0.1:%d" % d.port, options=opts)
        stub = pb_grpc.MotionDbStub(channel)
        pid = d.proc.pid
        print("daemon start: VmRSS %.0f MB" % (rss_kib(pid) / 1024))

        caps = () if args.streams_only else ((args.channels, "at the cap"),
                                               (2 * args.channels, "past the cap"))
        if args.from_file and caps:
            caps = ((0, "at the cap"),)
        for channels, label in caps:
            if args.from_file:
                data = make_bvh_from(args.from_file, args.frames)
                head = data[: data.index(b"MOTION")]
                channels = sum(int(n) for n in re.findall(rb"CHANNELS\s+(\d+)", head))
            else:
                data = make_bvh(args.frames, channels)
            reset_peak(pid)
            before = rss_kib(pid)
            t0 = time.time()
            try:
                r = upload(stub, pb, data, not args.no_size)
                outcome = "stored, %d frames x %d channels" % (r.clip.frames, r.clip.channels)
            except grpc.RpcError as e:
                outcome = "%s: %s" % (e.code().name, e.details()[:120])
            wall = time.time() - t0
            peak = rss_kib(pid, "VmHWM")
            print("upload %s: %d x %d = %d values, %.1f MB of BVH: %s in %.1f s; daemon VmRSS "
                  "before %.0f MB, peak %.0f MB (%.2f x the binary size %.0f MB), after %.0f MB"
                  % (label, args.frames, channels, args.frames * channels, len(data) / 1e6,
                     outcome, wall, before / 1024, peak / 1024,
                     (peak - before) * 1024 / (args.frames * channels * 8),
                     args.frames * channels * 8 / 1e6, rss_kib(pid) / 1024))
            del data

        # Idle streams: a header and stream_mb MiB each, then nothing.
        release = threading.Event()
        results = []
        chunk = b"x" * (1 << 20)

        def idle_requests():
            yield pb.UploadClipRequest(header=pb.UploadHeader(name="idle"))
            for _ in range(args.stream_mb):
                yield pb.UploadClipRequest(chunk=chunk)
            release.wait(args.idle_timeout * 6)

        reset_peak(pid)
        before = rss_kib(pid)
        t0 = time.time()
        futures = [stub.UploadClip.future(idle_requests(), timeout=args.idle_timeout * 8)
                   for _ in range(args.streams)]
        time.sleep(min(5, args.idle_timeout / 2))
        open_rss = rss_kib(pid)
        for f in futures:
            try:
                f.result()
                results.append("OK")
            except grpc.RpcError as e:
                results.append(e.code().name)
        closed_after = time.time() - t0
        time.sleep(2)  # the watchdog's next pass trims the freed heap
        after = rss_kib(pid)
        release.set()
        codes = {c: results.count(c) for c in sorted(set(results))}
        print("%d idle streams x %d MB: daemon VmRSS before %.0f MB, while open %.0f MB, peak "
              "%.0f MB; all closed after %.1f s (upload_idle_timeout_seconds %d): %s; VmRSS "
              "after %.0f MB" % (args.streams, args.stream_mb, before / 1024, open_rss / 1024,
                                 rss_kib(pid, "VmHWM") / 1024, closed_after, args.idle_timeout,
                                 codes, after / 1024))
        channel.close()
        d.stop()


if __name__ == "__main__":
    main()
