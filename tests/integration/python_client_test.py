#!/usr/bin/env python3
"""A second client, written against proto/motiondb/v1/motiondb.proto with Debian's
python3-grpcio, proving the API is usable from Python pipelines: health check, upload (client
streaming), similar, blend (stored, then downloaded by streaming), errors as status codes.

Starts its own motiondbd (loopback, port 0, fresh SQLite file in a temp dir). Exit 0 when every
check passes, 1 on a failure, 77 (ctest: skipped) when grpc for Python is not installed.

  python_client_test.py --bin-dir build/bin --stubs build/proto/python \
      --fixtures tests/data/server [--corpus ../shared/corpus]
"""
import argparse
import importlib.util
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import traceback

CHUNK = 1 << 20


def load_module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Daemon:
    def __init__(self, bin_dir, workdir):
        self.log_path = os.path.join(workdir, "daemon.log")
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            [os.path.join(bin_dir, "motiondbd"), "--listen", "127.0.0.1:0",
             "--db", os.path.join(workdir, "db.sqlite"), "--log-format", "json"],
            stderr=self.log, stdin=subprocess.DEVNULL)
        deadline = time.time() + 30
        self.port = None
        while time.time() < deadline and self.port is None:
            if self.proc.poll() is not None:
                raise RuntimeError("motiondbd exited: " + self.log_text())
            m = re.search(r'"port":(\d+)', self.log_text())
            if m:
                self.port = int(m.group(1))
            else:
                time.sleep(0.05)
        if self.port is None:
            raise RuntimeError("motiondbd did not report its port: " + self.log_text())
        self.address = "127.0.0.1:%d" % self.port

    def log_text(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=30)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--stubs", required=True)
    ap.add_argument("--fixtures", required=True)
    ap.add_argument("--corpus", default="")
    args = ap.parse_args()

    try:
        import grpc  # noqa: F401  (python3-grpcio)
    except ImportError:
        print("SKIPPED: python3-grpcio is not installed")
        return 77
    sys.path.insert(0, args.stubs)
    from motiondb.v1 import motiondb_pb2 as pb
    from motiondb.v1 import motiondb_pb2_grpc as pb_grpc
    # grpc.health.v1 would collide with the installed grpc package: load it by path.
    health_pb2 = load_module("motiondb_health_pb2",
                             os.path.join(args.stubs, "grpc/health/v1/health_pb2.py"))

    passed, failed = [], []

    def check(name, fn):
        try:
            fn()
            passed.append(name)
            print("ok   " + name)
        except Exception:  # a failed check is reported and the others still run
            failed.append(name)
            print("FAIL " + name)
            traceback.print_exc()

    def fixture(name):
        with open(os.path.join(args.fixtures, name), "rb") as f:
            return f.read()

    def upload(stub, name, data, tags=None):
        def messages():
            yield pb.UploadClipRequest(header=pb.UploadHeader(name=name, tags=tags or {}))
            for off in range(0, len(data), CHUNK):
                yield pb.UploadClipRequest(chunk=data[off:off + CHUNK])
        return stub.UploadClip(messages(), timeout=60)

    with tempfile.TemporaryDirectory(prefix="motiondb_py_") as workdir:
        daemon = Daemon(args.bin_dir, workdir)
        channel = grpc.insecure_channel(daemon.address, options=[
            ("grpc.max_receive_message_length", -1), ("grpc.max_send_message_length", -1)])
        stub = pb_grpc.MotionDbStub(channel)
        ids = {}

        def health():
            call = channel.unary_unary(
                "/grpc.health.v1.Health/Check",
                request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
                response_deserializer=health_pb2.HealthCheckResponse.FromString)
            for service in ("", "motiondb.v1.MotionDb"):
                resp = call(health_pb2.HealthCheckRequest(service=service), timeout=10)
                assert resp.status == health_pb2.HealthCheckResponse.SERVING, resp

        def reflection():
            # grpc_reflection is not packaged for Debian: speak the v1alpha protocol by hand.
            # ServerReflectionRequest{list_services: ""} is field 7 (length-delimited), empty.
            call = channel.stream_stream(
                "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                request_serializer=lambda b: b, response_deserializer=lambda b: b)
            replies = list(call(iter([b"\x3a\x00"]), timeout=10))
            assert replies and b"motiondb.v1.MotionDb" in replies[0], replies

        def upload_fixtures():
            for name in ("chain_walk.bvh", "chain_sway.bvh", "two_joint_other.bvh"):
                resp = upload(stub, name, fixture(name), {"source": "python"})
                assert resp.created, resp
                assert re.fullmatch(r"[0-9a-f]{64}", resp.id), resp.id
                ids[name] = resp.id
            again = upload(stub, "again", fixture("chain_walk.bvh"))
            assert not again.created and again.id == ids["chain_walk.bvh"]
            if args.corpus and os.path.isdir(args.corpus):
                base = os.path.join(args.corpus, "labelled/bandai-namco-1")
                for name in ("dataset-1_walk_angry_001.bvh", "dataset-1_walk_happy_001.bvh",
                             "dataset-1_run_angry_001.bvh"):
                    with open(os.path.join(base, name), "rb") as f:
                        ids[name] = upload(stub, name, f.read()).id
            stats = stub.GetStats(pb.GetStatsRequest(), timeout=10)
            assert stats.clips == len(ids), stats

        def similar():
            q = ids["chain_walk.bvh"]
            resp = stub.FindSimilar(pb.FindSimilarRequest(clip_id=q, limit=10), timeout=30)
            assert resp.query == q
            assert len(resp.results) == len(ids) - 1, resp
            assert all(r.clip.id != q for r in resp.results)
            keys = [(not r.similar, r.distance) for r in resp.results]
            assert keys == sorted(keys), keys
            by_bytes = stub.FindSimilar(
                pb.FindSimilarRequest(bvh=fixture("chain_walk.bvh"), limit=1), timeout=30)
            assert by_bytes.results[0].clip.id == q and by_bytes.results[0].distance == 0.0

        def blend():
            req = pb.BlendRequest(clip_a_id=ids["chain_walk.bvh"], clip_b_id=ids["chain_sway.bvh"],
                                  cut_a=6, cut_b=4, before=2, after=3, store=True,
                                  store_name="py-blend", tags={"source": "python"})
            resp = stub.Blend(req, timeout=30)
            assert resp.frames == 6 + 12 - 4 and (resp.t1, resp.t0, resp.t2) == (4, 6, 9), resp
            assert resp.bvh.startswith(b"HIERARCHY"), resp.bvh[:20]
            assert resp.stored_clip_id
            chunks = list(stub.DownloadClip(pb.DownloadClipRequest(id=resp.stored_clip_id,
                                                                   chunk_bytes=100), timeout=30))
            assert chunks[0].clip.name == "py-blend"
            assert list(chunks[0].clip.provenance.parent_ids) == [req.clip_a_id, req.clip_b_id]
            assert b"".join(c.chunk for c in chunks) == resp.bvh
            if "dataset-1_run_angry_001.bvh" in ids:
                real = stub.Blend(pb.BlendRequest(
                    clip_a_id=ids["dataset-1_walk_angry_001.bvh"],
                    clip_b_id=ids["dataset-1_run_angry_001.bvh"], cut_a=60, cut_b=10),
                    timeout=60)
                assert real.quality.blend_peak > 0 and real.t1 == 50 and real.t2 == 70, real

        def errors():
            try:
                stub.GetClip(pb.GetClipRequest(id="0" * 64), timeout=10)
                raise AssertionError("expected NOT_FOUND")
            except grpc.RpcError as e:
                assert e.code() == grpc.StatusCode.NOT_FOUND, e
            try:
                upload(stub, "bad", fixture("bad_channel.bvh"))
                raise AssertionError("expected INVALID_ARGUMENT")
            except grpc.RpcError as e:
                assert e.code() == grpc.StatusCode.INVALID_ARGUMENT, e
                assert re.match(r"9:\d+: ", e.details()), e.details()
            try:
                stub.Blend(pb.BlendRequest(clip_a_id=ids["chain_walk.bvh"],
                                           clip_b_id=ids["two_joint_other.bvh"], cut_a=3,
                                           cut_b=1, before=1, after=1), timeout=10)
                raise AssertionError("expected FAILED_PRECONDITION")
            except grpc.RpcError as e:
                assert e.code() == grpc.StatusCode.FAILED_PRECONDITION, e

        try:
            check("health", health)
            check("reflection", reflection)
            check("upload", upload_fixtures)
            check("similar", similar)
            check("blend", blend)
            check("errors", errors)
        finally:
            channel.close()
            code = daemon.stop()

        def sigterm_exit_zero():
            assert code == 0, "motiondbd exited with %s" % code
        check("sigterm_exit_zero", sigterm_exit_zero)

    print("%d passed, %d failed" % (len(passed), len(failed)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
