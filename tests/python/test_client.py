#!/usr/bin/env python3
"""The motiondb Python package (client/python) against a real motiondbd on loopback, with the
hand-made fixtures of tests/data/server and real corpus clips.

Run by ctest as `python_client` (tests/CMakeLists.txt sets PYTHONPATH=build/python and
MOTIONDB_BIN_DIR / MOTIONDB_CORPUS / MOTIONDB_TEST_DATA). By hand:
  PYTHONPATH=build/python MOTIONDB_BIN_DIR=build/bin /usr/bin/python3 tests/python/test_client.py
Exit code 77 (ctest: skipped) when python3-grpcio is missing, or when the corpus is absent (the
fixture tests still run first, and a failure among them still fails).
"""
import hashlib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from daemon import Daemon, environment  # noqa: E402

try:
    import grpc
    import motiondb
except ImportError as e:  # reported, and the suite is skipped (77)
    motiondb = None
    IMPORT_ERROR = e

ENV = environment()
# 77 tells ctest "skipped"; with MOTIONDB_REQUIRE_TOOLS=1 (.ci/run) a missing module or corpus
# is a failure instead, so a package the install script forgot cannot hide behind a skip.
MISSING = 1 if os.environ.get("MOTIONDB_REQUIRE_TOOLS") == "1" else 77
BANDAI = os.path.join(ENV["corpus"], "labelled", "bandai-namco-1")
HAVE_CORPUS = os.path.isdir(BANDAI)
needs_corpus = unittest.skipUnless(HAVE_CORPUS, "corpus not found at %s" % ENV["corpus"])

daemon = None
workdir = None
UMASK = os.umask(0o022)
os.umask(UMASK)


def fixture(name):
    return os.path.join(ENV["fixtures"], "server", name)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def manifest():
    rows = {}
    with open(os.path.join(ENV["corpus"], "MANIFEST.tsv"), encoding="utf-8") as f:
        header = f.readline().rstrip("\n").split("\t")
        for line in f:
            row = dict(zip(header, line.rstrip("\n").split("\t")))
            rows[row["path"]] = row
    return rows


def setUpModule():
    global daemon, workdir
    workdir = tempfile.TemporaryDirectory(prefix="motiondb_pytest_")
    daemon = Daemon(ENV["bin_dir"], workdir.name)


def tearDownModule():
    code = daemon.stop()
    workdir.cleanup()
    if code != 0:
        raise AssertionError("motiondbd exited with %s after SIGTERM" % code)


class ClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.db = motiondb.Client(daemon.address, timeout=30)
        cls.ids = {}
        for name in ("chain_walk.bvh", "chain_sway.bvh", "two_joint_other.bvh"):
            r = cls.db.upload(fixture(name), tags={"source": "fixture"})
            cls.ids[name] = r.id

    @classmethod
    def tearDownClass(cls):
        cls.db.close()

    def test_health(self):
        self.assertEqual(self.db.health(), "SERVING")
        self.assertEqual(self.db.health(""), "SERVING")

    def test_server_reflection_lists_the_service(self):
        # grpc_reflection is not packaged for Debian: speak v1alpha by hand (kept from the
        # earlier raw-stub test). ServerReflectionRequest{list_services: ""} is field 7, empty.
        with grpc.insecure_channel(daemon.address) as channel:
            call = channel.stream_stream(
                "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                request_serializer=lambda b: b, response_deserializer=lambda b: b)
            replies = list(call(iter([b"\x3a\x00"]), timeout=10))
        self.assertTrue(replies and b"motiondb.v1.MotionDb" in replies[0], replies)

    def test_upload_file_is_content_addressed(self):
        path = fixture("chain_walk.bvh")
        again = self.db.upload(path, name="again")
        self.assertIsInstance(again, motiondb.UploadResult)
        self.assertFalse(again.created)
        self.assertEqual(again.id, self.ids["chain_walk.bvh"])
        self.assertEqual(again.id, hashlib.sha256(read(path)).hexdigest())
        clip = self.db.get(again.id)
        self.assertEqual(clip.name, "chain_walk.bvh")  # the first upload's name is kept
        self.assertEqual(clip.tags, {"source": "fixture"})
        self.assertEqual((clip.joints, clip.size_bytes), (4, os.path.getsize(path)))
        self.assertAlmostEqual(clip.duration_seconds, (clip.frames - 1) * clip.frame_time)
        self.assertIsNone(clip.provenance)

    def test_upload_bytes(self):
        r = self.db.upload_bytes(read(fixture("chain_sway.bvh")), "sway-bytes")
        self.assertEqual(r.id, self.ids["chain_sway.bvh"])

    def test_upload_many_in_one_call(self):
        good = read(fixture("chain_sway.bvh"))
        rs = self.db.upload_many([("many-sway", good), ("many-bad", read(fixture("bad_channel.bvh"))),
                                  ("many-sway-again", good)])
        self.assertEqual(len(rs), 3)
        self.assertEqual(rs[0].id, self.ids["chain_sway.bvh"])
        self.assertFalse(rs[0].created)
        self.assertIsInstance(rs[1].error, motiondb.InvalidArgument)
        self.assertEqual(rs[1].error.line, 9)
        self.assertFalse(rs[1].id)
        self.assertEqual(rs[2].id, rs[0].id)

    def test_upload_progress_reports_each_file_once(self):
        events = []
        data = b"".join([read(fixture("chain_walk.bvh")).rstrip(b"\n"), b"\n"])
        # A file over 2 MiB (the fixture, its frames repeated) so there are three chunks.
        head, motion = data.split(b"MOTION\n")
        lines = motion.split(b"\n")
        rows = [l for l in lines[2:] if l.strip()]
        reps = (2_500_000 // len(b"\n".join(rows))) + 1
        body = b"\n".join(rows * reps) + b"\n"
        big = head + b"MOTION\nFrames: %d\n" % (len(rows) * reps) + lines[1] + b"\n" + body
        path = os.path.join(workdir.name, "big_walk.bvh")
        with open(path, "wb") as f:
            f.write(big)
        r = self.db.upload(path, progress=events.append)
        self.assertTrue(r.created)
        self.assertEqual(r.clip.frames, len(rows) * reps)
        # Once per file, when it is done (the file is 3 chunks long).
        self.assertEqual(len(events), 1)
        self.assertTrue(events[0].done)
        self.assertIsNone(events[0].error)
        self.assertEqual((events[0].bytes_sent, events[0].bytes_total), (len(big), len(big)))
        self.db.delete(r.id)

    def test_get_with_signature(self):
        clip = self.db.get(self.ids["chain_walk.bvh"], signature=True)
        sig = clip.signature
        self.assertIsInstance(sig, motiondb.Signature)
        self.assertEqual(len(sig.joints), clip.joints)
        self.assertEqual(sig.settings.energy_mode, "rotvec")
        self.assertEqual(sig.settings.normalization, "per-second")
        self.assertEqual(sig.major_joints, sig.clusters[0].joints)
        self.assertEqual(sorted(j.name for j in sig.joints if j.cluster == 0),
                         sorted(sig.major_joints))
        self.assertIsNone(self.db.get(clip.id).signature)

    def test_download_is_byte_identical(self):
        cid = self.ids["chain_sway.bvh"]
        self.assertEqual(self.db.download(cid), read(fixture("chain_sway.bvh")))
        out = os.path.join(workdir.name, "sway_download.bvh")
        info = self.db.download(cid, out)
        self.assertEqual(info.id, cid)
        self.assertEqual(read(out), read(fixture("chain_sway.bvh")))
        self.assertEqual(os.stat(out).st_mode & 0o777, 0o666 & ~UMASK)
        self.assertEqual(sorted(os.listdir(workdir.name)).count("sway_download.bvh"), 1)
        self.assertFalse([n for n in os.listdir(workdir.name) if n.endswith(".part")])
        with self.assertRaises(motiondb.NotFound):  # a failed download leaves no file
            self.db.download("1" * 64, os.path.join(workdir.name, "missing.bvh"))
        self.assertFalse([n for n in os.listdir(workdir.name) if "missing" in n])

    def test_similar_by_id_path_and_bytes(self):
        q = self.ids["chain_walk.bvh"]
        by_id = self.db.similar(q, limit=50, order="verdict_first")
        self.assertEqual(by_id.query, q)
        self.assertNotIn(q, [r.clip.id for r in by_id])
        keys = [(not r.similar, r.distance) for r in by_id]
        self.assertEqual(keys, sorted(keys))  # verdict first, then by distance
        default = self.db.similar(q, limit=50)  # nearest first
        self.assertEqual([r.distance for r in default], sorted(r.distance for r in default))
        by_path = self.db.similar(fixture("chain_walk.bvh"), limit=1, order="distance")
        self.assertEqual(by_path.query, "")
        self.assertEqual((by_path[0].clip.id, by_path[0].distance), (q, 0.0))
        by_bytes = self.db.similar(read(fixture("chain_walk.bvh")), limit=1, order="distance")
        self.assertEqual(by_bytes[0].clip.id, q)
        dist = self.db.similar(q, limit=50, order="distance")
        self.assertEqual([r.distance for r in dist], sorted(r.distance for r in dist))
        self.assertEqual(sorted(r.clip.id for r in dist), sorted(r.clip.id for r in by_id))
        with self.assertRaises(ValueError):
            self.db.similar(q, order="nearest")

    def test_blend_returns_bytes_and_stores(self):
        a, b = self.ids["chain_walk.bvh"], self.ids["chain_sway.bvh"]
        out = self.db.blend(a, b, cut_a=6, cut_b=4, before=2, after=3)
        self.assertIsInstance(out, bytes)
        self.assertTrue(out.startswith(b"HIERARCHY"))
        self.assertEqual((out.t1, out.t0, out.t2, out.frames), (4, 6, 9, 6 + 12 - 4))
        self.assertEqual(out.stored_clip_id, "")
        self.assertGreater(out.quality.cut_peak, 0)
        stored = self.db.blend(self.db.get(a), b, cut_a=6, cut_b=4, before=2, after=3,
                               store=True, store_name="py-blend", tags={"kind": "blend"},
                               parent_tags=False)
        self.assertEqual(bytes(stored), bytes(out))
        info = self.db.get(stored.stored_clip_id)
        self.assertEqual((info.name, info.tags), ("py-blend", {"kind": "blend"}))
        self.assertEqual(info.provenance.operation, "blend")
        self.assertEqual(info.provenance.parent_ids, [a, b])
        self.assertEqual(self.db.download(info), bytes(out))
        omitted = self.db.blend(a, b, cut_a=6, cut_b=4, before=2, after=3, store=True,
                                store_name="py-blend", omit_bvh=True)
        self.assertEqual((len(omitted), omitted.bvh_omitted), (0, True))
        self.assertEqual(omitted.stored_clip_id, stored.stored_clip_id)
        self.assertFalse(omitted.created)
        # By name and id prefix; the parents' tags carried unless parent_tags=False.
        tagged = self.db.blend("chain_walk.bvh", b[:8], cut_a=7, cut_b=4, before=2, after=3,
                               store=True, tags={"kind": "blend"}, omit_bvh=True)
        self.assertEqual(tagged.clip_a, (a, "chain_walk.bvh"))
        self.assertEqual(tagged.clip_b, (b, "chain_sway.bvh"))
        info = self.db.get(tagged.stored_clip_id)
        self.assertEqual(info.name, "blend(chain_walk.bvh,chain_sway.bvh)")
        self.assertEqual(info.tags, {"source": "fixture", "kind": "blend"})
        self.assertEqual(tagged.max_offset_difference, 0.0)
        self.assertIsNone(tagged.auto_cut)
        # A parent of a stored blend is deleted only with force (here: the blend goes first).
        with self.assertRaises(motiondb.FailedPrecondition) as cm:
            self.db.delete(a)
        self.assertIn(tagged.stored_clip_id[:12], cm.exception.message)
        self.db.delete(tagged.stored_clip_id)

    def test_blend_plain_cut(self):
        a, b = self.ids["chain_walk.bvh"], self.ids["chain_sway.bvh"]
        blended = self.db.blend(a, b, cut_a=6, cut_b=4, before=2, after=3)
        cut = self.db.blend(a, b, cut_a=6, cut_b=4, before=2, after=3, plain_cut=True)
        self.assertNotEqual(bytes(cut), bytes(blended))
        self.assertEqual((cut.frames, cut.t2, cut.quality), (6 + 12 - 4, 9, blended.quality))

        def rows(text):
            motion = text.split(b"Frame Time:")[1].splitlines()[1:]
            return [[float(v) for v in line.split()] for line in motion if line.strip()]
        got, walk, sway = rows(cut), rows(read(fixture("chain_walk.bvh"))), rows(
            read(fixture("chain_sway.bvh")))
        # A's rows, then B's from cut_b with Hips' x and z moved onto A's at the cut.
        dx, dz = walk[6][0] - sway[4][0], walk[6][2] - sway[4][2]
        want = walk[:6] + [[r[0] + dx, r[1], r[2] + dz] + r[3:] for r in sway[4:]]
        self.assertEqual(len(got), len(want))
        for g, w in zip(got, want):
            for x, y in zip(g, w):
                self.assertAlmostEqual(x, y, places=4)
        stored = self.db.blend(a, b, cut_a=6, cut_b=4, before=2, after=3, plain_cut=True,
                               store=True, omit_bvh=True)
        info = self.db.get(stored.stored_clip_id)
        self.assertEqual((info.name, info.provenance.operation),
                         ("cut(chain_walk.bvh,chain_sway.bvh)", "plain_cut"))
        self.assertEqual(self.db.download(info), bytes(cut))
        self.db.delete(info)

    def test_blend_auto_cut(self):
        a, b = self.ids["chain_walk.bvh"], self.ids["chain_sway.bvh"]
        out = self.db.blend(a, b, before=2, after=2, auto_cut=True, cut_a_range=(3, 9),
                            cut_b_range=(0, 6), omit_bvh=True)
        self.assertIsInstance(out.auto_cut, motiondb.AutoCut)
        self.assertTrue(3 <= out.cut_a <= 9 and 0 <= out.cut_b <= 6)
        self.assertEqual((out.cut_a, out.t0), (out.auto_cut.cut_a, out.auto_cut.cut_a))
        self.assertGreaterEqual(out.auto_cut.cost, 0)
        self.assertEqual(out.auto_cut.pairs_compared, 7 * 7)
        plain = self.db.blend(a, b, cut_a=out.cut_a, cut_b=out.cut_b, before=2, after=2,
                              omit_bvh=True)
        self.assertEqual(plain.quality, out.quality)
        with self.assertRaises(ValueError):
            self.db.blend(a, b, cut_a=3, cut_b=1, auto_cut=True)
        with self.assertRaises(ValueError):
            self.db.blend(a, b)
        with self.assertRaises(ValueError):
            self.db.blend(a, b, auto_cut=True, cut_a_range=(3,))
        with self.assertRaises(motiondb.InvalidArgument):
            self.db.blend(a, b, before=2, after=2, auto_cut=True, cut_a_range=(0, 9))

    def test_handles_name_clips(self):
        cid = self.ids["chain_walk.bvh"]
        for handle in (cid, cid[:6], cid[:12], "chain_walk.bvh"):
            self.assertEqual(self.db.get(handle).id, cid)
        self.assertEqual(self.db.recommend("chain_walk.bvh").clip.id, cid)
        self.assertEqual(self.db.similar("chain_walk.bvh").query, cid)
        self.assertEqual(self.db.download(cid[:10]), read(fixture("chain_walk.bvh")))
        with self.assertRaises(motiondb.NotFound):
            self.db.similar("deadbeef")
        for bad in ("", "a\x00b", "x" * 1025, 7, None):
            with self.assertRaises(ValueError):
                self.db.get(bad)
        # Names are unique: other bytes under a stored name are refused.
        with self.assertRaises(motiondb.AlreadyExists):
            self.db.upload_bytes(read(fixture("chain_walk.bvh")) + b"\n\n", "chain_walk.bvh")
        with self.assertRaises(ValueError):
            self.db.upload(workdir.name, name="one-name")

    def test_recommend_matches_signature(self):
        cid = self.ids["chain_walk.bvh"]
        rec = self.db.recommend(cid)
        sig = self.db.get(cid, signature=True).signature
        self.assertEqual(rec.major_joints, sig.major_joints)
        self.assertEqual(sorted(m.name for m in rec.minor_joints),
                         sorted(j.name for j in sig.joints if j.cluster != 0))
        self.assertTrue(all(m.cluster >= 1 for m in rec.minor_joints))
        self.assertTrue(rec.recommendation)

    def test_analyze_equals_stored_signature(self):
        stored = self.db.get(self.ids["chain_walk.bvh"], signature=True).signature
        by_path = self.db.analyze(fixture("chain_walk.bvh"))
        self.assertEqual((by_path.joints, by_path.channels), (4, 15))
        self.assertEqual([j.energy for j in by_path.signature.joints],
                         [j.energy for j in stored.joints])
        euler = self.db.analyze(read(fixture("chain_walk.bvh")),
                                settings=motiondb.AnalysisSettings(energy_mode="euler"))
        self.assertEqual(euler.signature.settings.energy_mode, "euler")
        with self.assertRaises(ValueError):
            self.db.analyze(fixture("chain_walk.bvh"),
                            settings=motiondb.AnalysisSettings(energy_mode="quaternion"))

    def test_list_follows_pages_and_filters(self):
        every = list(self.db.list(page_size=2))
        self.assertEqual(len(every), self.db.stats().clips)
        self.assertEqual(len({c.id for c in every}), len(every))
        self.assertEqual([(c.name, c.id) for c in every], sorted((c.name, c.id) for c in every))
        tagged = list(self.db.list(tags={"source": "fixture"}, page_size=1))
        self.assertEqual(sorted(c.id for c in tagged), sorted(self.ids.values()))
        self.assertEqual([c.name for c in self.db.list(name_prefix="chain_s")],
                         ["chain_sway.bvh"])
        self.assertEqual(self.db.count(), len(every))
        self.assertEqual(self.db.count(tags={"source": "fixture"}), len(tagged))
        self.assertEqual(self.db.count(name_prefix="chain_s"), 1)
        self.assertEqual(self.db.count(name_prefix="no such prefix"), 0)

    def test_delete(self):
        path = os.path.join(workdir.name, "walk_copy.bvh")
        with open(path, "wb") as f:
            f.write(read(fixture("chain_walk.bvh")) + b"\n")  # other bytes, another id
        r = self.db.upload(path)
        self.assertTrue(r.created)
        self.db.delete(r)
        with self.assertRaises(motiondb.NotFound):
            self.db.get(r.id)
        with self.assertRaises(motiondb.NotFound):
            self.db.delete(r.id)

    def test_errors_carry_code_and_message(self):
        with self.assertRaises(motiondb.NotFound) as cm:
            self.db.get("0" * 64)
        e = cm.exception
        self.assertIsInstance(e, motiondb.MotionDbError)
        self.assertEqual(e.code, "NOT_FOUND")
        self.assertIn("0" * 64, e.message)
        self.assertEqual(e.details["method"], "GetClip")
        with self.assertRaises(motiondb.InvalidArgument) as cm:
            self.db.upload(fixture("bad_channel.bvh"))
        e = cm.exception
        self.assertEqual((e.code, e.line), ("INVALID_ARGUMENT", 9))
        self.assertGreater(e.column, 0)
        self.assertEqual(e.details["path"], fixture("bad_channel.bvh"))
        self.assertIn("bad_channel.bvh", str(e))
        with self.assertRaises(motiondb.FailedPrecondition) as cm:
            self.db.blend(self.ids["chain_walk.bvh"], self.ids["two_joint_other.bvh"], cut_a=3,
                          cut_b=1, before=1, after=1)
        self.assertTrue(cm.exception.message)
        with self.assertRaises(motiondb.InvalidArgument):
            self.db.blend(self.ids["chain_walk.bvh"], self.ids["chain_sway.bvh"], cut_a=6,
                          cut_b=4, before=100, after=3)
        with self.assertRaises(ValueError):
            self.db.get("")
        with self.assertRaises(ValueError):
            self.db.get(42)
        with self.assertRaises(motiondb.NotFound):
            self.db.get("not-a-stored-name")

    def test_upload_folder_skip_errors(self):
        folder = os.path.join(workdir.name, "mixed")
        os.makedirs(os.path.join(folder, "sub"))
        os.symlink(fixture("chain_walk.bvh"), os.path.join(folder, "sub", "walk.BVH"))
        os.symlink(fixture("bad_channel.bvh"), os.path.join(folder, "bad.bvh"))
        os.symlink(fixture("chain_sway.bvh"), os.path.join(folder, "sway.bvh"))
        with open(os.path.join(folder, "notes.txt"), "w") as f:
            f.write("not a clip")
        results = self.db.upload(folder, on_error="skip")
        self.assertEqual([os.path.relpath(r.path, folder) for r in results],
                         ["bad.bvh", "sub/walk.BVH", "sway.bvh"])
        self.assertIsInstance(results[0].error, motiondb.InvalidArgument)
        self.assertEqual([r.id for r in results[1:]],
                         [self.ids["chain_walk.bvh"], self.ids["chain_sway.bvh"]])
        with self.assertRaises(motiondb.InvalidArgument):
            self.db.upload(folder)
        with self.assertRaises(FileNotFoundError):
            self.db.upload(os.path.join(folder, "missing.bvh"))


class CorpusTest(unittest.TestCase):
    """Real clips: a folder upload with progress, metadata against MANIFEST.tsv, a real blend."""

    @classmethod
    def setUpClass(cls):
        cls.db = motiondb.Client(daemon.address, timeout=60)

    @classmethod
    def tearDownClass(cls):
        cls.db.close()

    @needs_corpus
    def test_folder_upload_matches_manifest_and_downloads(self):
        names = ["dataset-1_walk_angry_001.bvh", "dataset-1_walk_happy_001.bvh",
                 "dataset-1_run_angry_001.bvh", "dataset-1_run_happy_001.bvh",
                 "dataset-1_bow_angry_001.bvh", "dataset-1_bow_happy_001.bvh"]
        folder = os.path.join(workdir.name, "bandai")
        for i, n in enumerate(names):  # links into nested folders: the corpus is read-only
            d = os.path.join(folder, "part%d" % (i % 2))
            os.makedirs(d, exist_ok=True)
            os.symlink(os.path.join(BANDAI, n), os.path.join(d, n))
        events = []
        results = self.db.upload(folder, tags={"set": "bandai"}, progress=events.append)
        self.assertEqual(len(results), len(names))
        done = [e for e in events if e.done]
        self.assertEqual(len(events), len(names))  # each file once, when it is done
        self.assertEqual([e.file_index for e in done], list(range(len(names))))
        self.assertTrue(all(e.file_count == len(names) for e in events))
        rows = manifest()
        for r in results:
            row = rows["labelled/bandai-namco-1/" + os.path.basename(r.path)]
            self.assertEqual(r.clip.name, os.path.relpath(r.path, folder))
            self.assertEqual((r.clip.joints, r.clip.frames, r.clip.size_bytes),
                             (int(row["joints"]), int(row["frames"]), int(row["bytes"])))
            self.assertAlmostEqual(r.clip.frame_time, float(row["frame_time"]), places=6)
            self.assertEqual(self.db.download(r.id), read(r.path))
        listed = list(self.db.list(tags={"set": "bandai"}, page_size=4))
        self.assertEqual(sorted(c.id for c in listed), sorted(r.id for r in results))
        by_name = {os.path.basename(r.path): r for r in results}
        walk, run = by_name["dataset-1_walk_angry_001.bvh"], by_name["dataset-1_run_angry_001.bvh"]
        out = self.db.blend(walk.id, run.id, cut_a=60, cut_b=10)
        self.assertEqual((out.t1, out.t0, out.t2), (50, 60, 70))
        self.assertEqual(out.frames, 60 + run.clip.frames - 10)
        self.assertGreater(out.quality.blend_peak, 0)
        self.assertLess(out.quality.blend_peak, out.quality.cut_peak)
        hits = self.db.similar(os.path.join(BANDAI, "dataset-1_walk_angry_001.bvh"),
                               limit=3, order="distance")
        self.assertEqual(hits[0].clip.id, walk.id)
        self.assertEqual(hits[0].distance, 0.0)

    @needs_corpus
    def test_similar_filters_and_mirrored(self):
        styles = ["proud", "tired", "old", "sad"]  # not uploaded by the other tests
        ids = {}
        for i, style in enumerate(styles):
            path = os.path.join(BANDAI, "dataset-1_walk_%s_001.bvh" % style)
            ids[style] = self.db.upload(path, name="filters-" + style,
                                        tags={"filters": "on", "half": "ab"[i % 2]}).id
        q = ids["proud"]
        # Tags: only clips with every tag; `limit` of them when enough match.
        hits = self.db.similar(q, limit=1, order="distance", tags={"filters": "on", "half": "b"})
        self.assertEqual(len(hits), 1)
        self.assertEqual(self.db.get(hits[0].clip.id).tags["half"], "b")
        self.assertEqual(len(self.db.similar(q, tags={"filters": "on"}, limit=10)), 3)
        # A stored blend of the query is left out unless include_derived.
        blend = self.db.blend(q, ids["tired"], cut_a=30, cut_b=10, store=True,
                              store_name="filters-blend", tags={"filters": "on"})
        plain = [r.clip.id for r in self.db.similar(q, tags={"filters": "on"}, limit=10)]
        self.assertNotIn(blend.stored_clip_id, plain)
        derived = [r.clip.id for r in self.db.similar(q, tags={"filters": "on"}, limit=10,
                                                      include_derived=True)]
        self.assertIn(blend.stored_clip_id, derived)
        # Mirrored: the query's mirror is searched too; results say which found them.
        both = self.db.similar(q, tags={"filters": "on"}, limit=10, mirrored=True)
        self.assertEqual(len(both), 3)
        self.assertNotIn(q, [r.clip.id for r in both])
        self.assertTrue(all(isinstance(r.mirrored, bool) for r in both))
        self.assertFalse(any(r.mirrored for r in self.db.similar(q, limit=10)))


def _openssl(*args, cwd):
    subprocess.run(["openssl"] + list(args), cwd=cwd, check=True, capture_output=True)


def make_pki(d):
    """A CA, a server certificate for 127.0.0.1/localhost and a client certificate (EC P-256)."""
    key = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    _openssl("req", "-x509", *key, "-keyout", "ca.key", "-out", "ca.pem", "-days", "1",
             "-subj", "/CN=motiondb-test-ca", cwd=d)
    with open(os.path.join(d, "server.ext"), "w") as f:
        f.write("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    for name, ext in (("server", ["-extfile", "server.ext"]), ("client", [])):
        _openssl("req", *key, "-keyout", name + ".key", "-out", name + ".csr",
                 "-subj", "/CN=motiondb-test-" + name, cwd=d)
        _openssl("x509", "-req", "-in", name + ".csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                 "-CAcreateserial", "-out", name + ".pem", "-days", "1", *ext, cwd=d)
    return {n: os.path.join(d, n) for n in ("ca.pem", "server.pem", "server.key", "client.pem",
                                            "client.key")}


def daemon_has_security():
    try:
        out = subprocess.run([os.path.join(ENV["bin_dir"], "motiondbd"), "--help"],
                             capture_output=True, text=True, timeout=10).stdout
    except OSError:
        return False
    return "--tokens-file" in out and "--tls-client-ca" in out and shutil.which("openssl")


class SecureClientTest(unittest.TestCase):
    """Tokens, TLS and mutual TLS against a motiondbd that requires all three."""

    @classmethod
    def setUpClass(cls):
        if not daemon_has_security():
            raise unittest.SkipTest("this motiondbd has no --tokens-file/--tls-client-ca, or "
                                    "openssl is missing")
        cls.dir = tempfile.TemporaryDirectory(prefix="motiondb_pysec_")
        d = cls.dir.name
        cls.pki = make_pki(d)
        cls.tokens = {role: "py-%s-secret-%s" % (role, os.urandom(8).hex())
                      for role in ("read", "write", "admin")}
        with open(os.path.join(d, "tokens.json"), "w") as f:
            json.dump({"tokens": [{"name": "py-" + role, "role": role,
                                   "sha256": hashlib.sha256(secret.encode()).hexdigest()}
                                  for role, secret in cls.tokens.items()]}, f)
        cls.daemon = Daemon(ENV["bin_dir"], d, [
            "--tls-cert", cls.pki["server.pem"], "--tls-key", cls.pki["server.key"],
            "--tls-client-ca", cls.pki["ca.pem"], "--tokens-file", os.path.join(d, "tokens.json")])

    @classmethod
    def tearDownClass(cls):
        code = cls.daemon.stop()
        log = cls.daemon.log_text()
        cls.dir.cleanup()
        assert code == 0, "secure motiondbd exited with %s" % code
        for secret in cls.tokens.values():
            assert secret not in log, "a token secret appears in the daemon's log"

    def client(self, role=None, token=None, **kw):
        args = dict(ca_cert=self.pki["ca.pem"], client_cert=self.pki["client.pem"],
                    client_key=self.pki["client.key"], timeout=10)
        args.update(kw)
        return motiondb.Client(self.daemon.address,
                               token=token or (self.tokens[role] if role else None), **args)

    def test_roles(self):
        with self.client() as db:
            with self.assertRaises(motiondb.Unauthenticated) as cm:
                list(db.list())
            self.assertEqual(cm.exception.code, "UNAUTHENTICATED")
            self.assertEqual(db.health(), "SERVING")  # health stays open
        with self.client(token="not-a-token") as db:
            with self.assertRaises(motiondb.Unauthenticated):
                db.stats()
        with self.client("read") as db:
            self.assertEqual(list(db.list()), [])
            with self.assertRaises(motiondb.PermissionDenied) as cm:
                db.upload(fixture("chain_walk.bvh"))
            self.assertIn("write", cm.exception.message)
        with self.client("write") as db:
            r = db.upload(fixture("chain_walk.bvh"))
            self.assertEqual(db.download(r), read(fixture("chain_walk.bvh")))
            with self.assertRaises(motiondb.PermissionDenied):
                db.stats()
        with self.client("admin") as db:
            self.assertGreaterEqual(db.stats().clips, 1)

    def test_pem_as_bytes_and_text(self):
        ca = read(self.pki["ca.pem"])
        with self.client("read", ca_cert=ca, client_cert=read(self.pki["client.pem"]),
                         client_key=read(self.pki["client.key"]).decode()) as db:
            self.assertTrue(db.tls)
            list(db.list())

    def test_transport_refusals(self):
        with motiondb.Client(self.daemon.address, token=self.tokens["admin"], timeout=5) as db:
            with self.assertRaises(motiondb.Unavailable):  # plaintext to a TLS port
                db.stats()
        with motiondb.Client(self.daemon.address, token=self.tokens["admin"],
                             ca_cert=self.pki["ca.pem"], timeout=5) as db:
            with self.assertRaises(motiondb.Unavailable):  # no client certificate (mTLS)
                db.stats()
        with self.client("admin", ca_cert=self.pki["client.pem"], timeout=5) as db:
            with self.assertRaises(motiondb.Unavailable):  # server cert not signed by this CA
                db.stats()


class ExampleTest(unittest.TestCase):
    """examples/pipeline.py end to end: a folder of corpus clips in, a spliced BVH out."""

    @needs_corpus
    def test_pipeline_example(self):
        folder = os.path.join(workdir.name, "example_in")
        os.makedirs(folder)
        for style in ("angry", "happy", "normal", "proud"):
            for action in ("walk", "run"):
                n = "dataset-1_%s_%s_001.bvh" % (action, style)
                os.symlink(os.path.join(BANDAI, n), os.path.join(folder, n))
        out = os.path.join(workdir.name, "example_out.bvh")
        src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        r = subprocess.run([sys.executable, os.path.join(src, "examples", "pipeline.py"), folder,
                            "--server", daemon.address, "-o", out, "--tag", "from=example"],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("8 clips", r.stdout)
        self.assertIn("<->", r.stdout)  # at least one near-duplicate pair listed
        stored = r.stdout.split("stored as ")[1].split(";")[0]
        with motiondb.Client(daemon.address) as db:
            info = db.get(stored)
            self.assertEqual(info.provenance.operation, "blend")
            self.assertEqual(info.tags.get("made_by"), "examples/pipeline.py")
            self.assertEqual(db.download(stored), read(out))
            analysis = db.analyze(out)  # the written file is a valid clip
            self.assertEqual(analysis.signature.frames, info.frames)


class ConnectionTest(unittest.TestCase):
    def test_nothing_listening_is_unavailable(self):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        with motiondb.Client("127.0.0.1:%d" % port, timeout=5) as db:
            with self.assertRaises(motiondb.Unavailable) as cm:
                db.stats()
        self.assertEqual(cm.exception.code, "UNAVAILABLE")

    def test_constructor_checks(self):
        with self.assertRaises(ValueError):
            motiondb.Client("127.0.0.1:1", client_cert=b"x")
        with self.assertRaises(ValueError):
            motiondb.Client("127.0.0.1:1", ca_cert=os.path.join(workdir.name, "missing.pem"))


def main():
    if motiondb is None:
        print("SKIPPED: cannot import grpc/motiondb (%s); python3-grpcio and the built package "
              "(PYTHONPATH=build/python) are needed" % IMPORT_ERROR)
        return MISSING
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        return 1
    if not HAVE_CORPUS:
        print("SKIPPED: corpus not found at %s; the corpus tests did not run" % ENV["corpus"])
        return MISSING
    return 0


if __name__ == "__main__":
    sys.exit(main())
