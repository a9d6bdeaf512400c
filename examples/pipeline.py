#!/usr/bin/env python3
"""A pipeline script with the motiondb Python client: upload a folder of BVH clips, find near
duplicates in the library, splice two clips on the server and save the result.

  PYTHONPATH=build/python /usr/bin/python3 examples/pipeline.py FOLDER [-o spliced.bvh]
      [--server 127.0.0.1:50051] [--token TOKEN] [--ca-cert ca.pem] [--tag key=value ...]
      [--threshold 0.2] [--blend NAME_A NAME_B]

Near duplicates: pairs of uploaded clips that are each other's nearest neighbour by the
server's ranking distance (FindSimilar, order "distance"), or whose distance is at most
--threshold. Splice: by default the two most alike clips that share a skeleton (a blend needs
one hierarchy), cut in the middle of A and a quarter into B, stored on the server with its
provenance and written to -o. See examples/README.md.
"""
import argparse
import os
import sys

import motiondb


def progress_bar():
    """An UploadProgress callback that draws one line on stderr."""
    def show(p):
        if p.done or not sys.stderr.isatty():
            if p.done:
                print("  [%d/%d] %s" % (p.file_index + 1, p.file_count, p.path), file=sys.stderr)
            return
        print("\r  [%d/%d] %s %3.0f%%" % (p.file_index + 1, p.file_count,
                                          os.path.basename(p.path),
                                          100.0 * p.bytes_sent / max(p.bytes_total, 1)),
              end="", file=sys.stderr)
    return show


def near_duplicates(db, clips, threshold):
    """(distance, a, b) for mutual nearest neighbours and pairs within threshold."""
    nearest, pairs = {}, {}
    for c in clips:
        hits = db.similar(c.id, limit=5, order="distance")
        if not len(hits):
            continue
        nearest[c.id] = hits[0].clip.id
        for h in hits:
            if h.distance <= threshold:
                pairs[tuple(sorted((c.id, h.clip.id)))] = h.distance
        first = hits[0]
        if nearest.get(first.clip.id) == c.id:  # each other's nearest
            pairs[tuple(sorted((c.id, first.clip.id)))] = first.distance
    by_id = {c.id: c for c in clips}
    found = [(d, by_id.get(a) or db.get(a), by_id.get(b) or db.get(b))
             for (a, b), d in pairs.items()]
    return sorted(found, key=lambda p: (p[0], p[1].name, p[2].name))


def choose_splice(db, clips, pairs, names):
    by_name = {c.name: c for c in clips}
    if names:
        missing = [n for n in names if n not in by_name]
        if missing:
            sys.exit("error: --blend: no uploaded clip named %s" % ", ".join(missing))
        return [(by_name[names[0]], by_name[names[1]])]
    return [(a, b) for _, a, b in pairs if a.skeleton_id == b.skeleton_id]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder")
    ap.add_argument("-o", "--out", default="spliced.bvh")
    ap.add_argument("--server", default=os.environ.get("MOTIONDB_SERVER", "127.0.0.1:50051"))
    ap.add_argument("--token", default=os.environ.get("MOTIONDB_TOKEN"))
    ap.add_argument("--ca-cert")
    ap.add_argument("--tag", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--threshold", type=float, default=0.2,
                    help="ranking distance at or below which two clips count as near duplicates")
    ap.add_argument("--blend", nargs=2, metavar=("NAME_A", "NAME_B"),
                    help="splice these two uploaded clips (names as stored) instead")
    args = ap.parse_args()
    tags = dict(t.split("=", 1) for t in args.tag)

    with motiondb.Client(args.server, token=args.token, ca_cert=args.ca_cert) as db:
        print("1. uploading %s to %s" % (args.folder, args.server))
        results = db.upload(args.folder, tags=tags, progress=progress_bar(), on_error="skip")
        failed = [r for r in results if r.error]
        clips = [r.clip for r in results if not r.error]
        print("   %d clips (%d new, %d already stored), %d refused"
              % (len(clips), sum(r.created for r in results), len(clips) -
                 sum(r.created for r in results), len(failed)))
        for r in failed:
            print("   refused %s: %s" % (r.path, r.error))
        stats = db.stats()
        print("   library: %d clips, %d frames, %d skeletons, %.1f MB"
              % (stats.clips, stats.frames, stats.skeletons, stats.database_bytes / 1e6))

        print("2. near duplicates (mutual nearest, or distance <= %g)" % args.threshold)
        pairs = near_duplicates(db, clips, args.threshold)
        for d, a, b in pairs[:15]:
            print("   %.3f  %s  <->  %s" % (d, a.name, b.name))
        if len(pairs) > 15:
            print("   ... %d pairs in all" % len(pairs))

        print("3. splicing")
        for a, b in choose_splice(db, clips, pairs, args.blend):
            cut_a, cut_b = a.frames // 2, b.frames // 4
            window = max(1, min(10, cut_a, b.frames - 1 - cut_b))
            try:
                out = db.blend(a, b, cut_a=cut_a, cut_b=cut_b, before=window, after=window,
                               store=True, store_name="splice(%s,%s)" % (a.name, b.name),
                               tags=dict(tags, made_by="examples/pipeline.py"))
            except (motiondb.FailedPrecondition, motiondb.InvalidArgument) as e:
                print("   %s + %s: %s" % (a.name, b.name, e.message))
                continue
            with open(args.out, "wb") as f:
                f.write(out)
            q = out.quality
            print("   %s (frames 0..%d) + %s (from frame %d): %d frames, window %d..%d"
                  % (a.name, cut_a, b.name, cut_b, out.frames, out.t1, out.t2))
            print("   peak angular acceleration %.0f deg/s^2 (plain cut: %.0f)"
                  % (q.blend_peak, q.cut_peak))
            print("   stored as %s; written to %s" % (out.stored_clip_id, args.out))
            return 0
        print("   no pair of clips could be spliced (a blend needs one skeleton)")
        return 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except motiondb.MotionDbError as e:
        sys.exit("error: %s" % e)
