#!/usr/bin/env python3
"""Independent reference for docs/method.md sections 2-3 (joint energy and grouping).

Written apart from the C++ engine to check it: its own BVH tokenizer, rotation MATRICES
(not quaternions) for the rotvec mode, its own axis-angle extraction, and a plain dynamic
programme for exact 1-D k-means that recomputes each segment's sum of squares from scratch.
Pure Python 3, standard library only.

usage: method_reference.py FILE.bvh [--energy rotvec|euler|paper|all]
                           [--normalize per-second|none|all] [--clusters K|auto] [--limits FILE]
prints one JSON object: frames, frame_time, height, joints [{name, depth, weight, energy,
energy_x, energy_y, energy_z, cluster}], clusters [{index, joints, energy, stddev}], k.
With "all" for either option it prints an object keyed "MODE NORMALIZE" holding one such
object per combination (one process for all six, which keeps the C++ test fast).
"""
import argparse
import json
import math
import sys

# ---------------------------------------------------------------- BVH (what section 2 needs)


def tokens_of(text):
    return text.split()  # any whitespace, CR and LF included


def parse_bvh(text):
    tok = tokens_of(text)
    pos = 0

    def take():
        nonlocal pos
        if pos >= len(tok):
            raise ValueError("unexpected end of file")
        t = tok[pos]
        pos += 1
        return t

    def expect(word):
        t = take()
        if t.upper() != word.upper():
            raise ValueError("expected %s, found %s" % (word, t))

    joints = []  # dicts: name, depth, channels (list of str), has_end_site
    expect("HIERARCHY")

    def parse_node(depth):
        name = take()
        j = {"name": name, "depth": depth, "channels": [], "end": False}
        joints.append(j)
        expect("{")
        while True:
            t = take()
            u = t.upper()
            if u == "OFFSET":
                take(); take(); take()
            elif u == "CHANNELS":
                n = int(take())
                j["channels"] = [take() for _ in range(n)]
            elif u == "JOINT":
                parse_node(depth + 1)
            elif u == "END":
                take()  # "Site"
                expect("{")
                expect("OFFSET")
                take(); take(); take()
                expect("}")
                j["end"] = True
            elif u == "}":
                return
            else:
                raise ValueError("unexpected token " + t)

    while True:
        t = take()
        if t.upper() == "ROOT":
            parse_node(0)
        elif t.upper() == "MOTION":
            break
        else:
            raise ValueError("expected ROOT or MOTION, found " + t)
    expect("Frames:")
    frames = int(take())
    expect("Frame")
    expect("Time:")
    frame_time = float(take())
    nch = sum(len(j["channels"]) for j in joints)
    data = [float(x) for x in tok[pos:]]
    if len(data) != frames * nch:
        raise ValueError("expected %d values, found %d" % (frames * nch, len(data)))
    rows = [data[f * nch:(f + 1) * nch] for f in range(frames)]
    col = 0
    for j in joints:
        j["col"] = col
        col += len(j["channels"])
    return joints, frames, frame_time, rows


# ---------------------------------------------------------------- rotations as 3x3 matrices


def axis_matrix(axis, deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    if axis == "X":
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == "Y":
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def joint_matrix(j, row):
    m = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for k, ch in enumerate(j["channels"]):
        if ch.lower().endswith("rotation"):
            m = matmul(m, axis_matrix(ch[0].upper(), row[j["col"] + k]))
    return m


def rotation_vector_deg(r):
    """Axis * angle (degrees) of rotation matrix r, angle in [0, 180]."""
    vx = r[2][1] - r[1][2]
    vy = r[0][2] - r[2][0]
    vz = r[1][0] - r[0][1]
    s2 = math.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin(angle)
    c2 = r[0][0] + r[1][1] + r[2][2] - 1.0  # 2 cos(angle)
    angle = math.atan2(s2, c2)
    if angle < 1e-300:
        return (0.0, 0.0, 0.0)
    if angle < math.pi - 1e-3:
        k = math.degrees(angle) / s2
        return (vx * k, vy * k, vz * k)
    # Near 180 degrees the skew part vanishes: take the axis from the symmetric part,
    # B = (R + I)/2 = n n^T (exactly at 180), sign from the skew part.
    b = [[(r[i][j] + r[j][i]) / 4.0 + (0.5 if i == j else 0.0) for j in range(3)] for i in range(3)]
    i = max(range(3), key=lambda d: b[d][d])
    n = [b[i][d] / math.sqrt(b[i][i]) for d in range(3)]
    v = (vx, vy, vz)
    if sum(n[d] * v[d] for d in range(3)) < 0:
        n = [-x for x in n]
    deg = math.degrees(angle)
    return (n[0] * deg, n[1] * deg, n[2] * deg)


def wrap(d):
    r = math.fmod(d, 360.0)
    if r <= -180.0:
        r += 360.0
    if r > 180.0:
        r -= 360.0
    return r


# ---------------------------------------------------------------- section 2: energy


def read_limits(path):
    table = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].split()
            if not line:
                continue
            name, axis, deg = line[0], line[1].lower(), float(line[2])
            t = table.setdefault(name, [180.0, 180.0, 180.0])
            for a in ("xyz" if axis == "*" else axis):
                t["xyz".index(a)] = deg
    return table


def energies(joints, frames, frame_time, rows, mode, normalize, limits):
    height = 0
    for j in joints:
        height = max(height, j["depth"] + (1 if j["end"] else 0))
    out = []
    duration = (frames - 1) * frame_time
    for j in joints:
        w = height - j["depth"]
        v = [0.0, 0.0, 0.0]
        rot = [k for k, ch in enumerate(j["channels"]) if ch.lower().endswith("rotation")]
        if rot and frames >= 2:
            if mode == "rotvec":
                prev = joint_matrix(j, rows[0])
                for t in range(frames - 1):
                    nxt = joint_matrix(j, rows[t + 1])
                    r = rotation_vector_deg(matmul(transpose(prev), nxt))
                    for a in range(3):
                        v[a] += abs(r[a])
                    prev = nxt
            else:
                for k in rot:
                    a = "XYZ".index(j["channels"][k][0].upper())
                    c = j["col"] + k
                    if mode == "euler":
                        v[a] += sum(abs(wrap(rows[t + 1][c] - rows[t][c])) for t in range(frames - 1))
                    else:
                        v[a] += abs(sum(rows[t + 1][c] - rows[t][c] for t in range(frames - 1)))
        rom = limits.get(j["name"], [180.0, 180.0, 180.0])
        terms = [w * v[a] / rom[a] for a in range(3)]
        if not rot or frames < 2:
            terms = [0.0, 0.0, 0.0]
        elif normalize == "per-second":
            terms = [x / duration for x in terms]
        out.append({"name": j["name"], "depth": j["depth"], "weight": w,
                    "energy": terms[0] + terms[1] + terms[2],
                    "energy_x": terms[0], "energy_y": terms[1], "energy_z": terms[2]})
    return height, out


# ---------------------------------------------------------------- section 3: grouping


def seg_ss(xs):
    m = sum(xs) / len(xs)
    return sum((x - m) ** 2 for x in xs)


def kmeans_1d(values, k):
    """Exact k-means of 1-D values: returns (labels ascending by value, within SS)."""
    u = sorted(set(values))
    k = max(1, min(k, len(u)))
    # expand distinct values back to their multiplicities for the segment cost
    groups = [[x for x in values if x == d] for d in u]
    m = len(u)
    INF = float("inf")
    cost = [[INF] * m for _ in range(k)]
    arg = [[0] * m for _ in range(k)]
    for i in range(m):
        cost[0][i] = seg_ss([x for g in groups[:i + 1] for x in g])
    for q in range(1, k):
        for i in range(q, m):
            for s in range(q, i + 1):  # last cluster = distinct values s..i
                c = cost[q - 1][s - 1] + seg_ss([x for g in groups[s:i + 1] for x in g])
                if c < cost[q][i]:
                    cost[q][i] = c
                    arg[q][i] = s
    label_of = {}
    end = m - 1
    for q in range(k - 1, -1, -1):
        s = arg[q][end] if q > 0 else 0
        for i in range(s, end + 1):
            label_of[u[i]] = q
        end = s - 1
    return [label_of[x] for x in values], cost[k - 1][m - 1], k


def auto_k(values, max_k=6, fraction=0.10):
    """docs/method.md section 3's automatic rule as documented in engine/grouping.h."""
    distinct = len(set(values))
    if distinct <= 1:
        return 1
    total = seg_ss(values)
    if not total > 0:
        return 1
    top = min(max_k, distinct)
    for k in range(2, top):
        if kmeans_1d(values, k)[1] <= fraction * total:
            return k
    return top


def group(values, clusters):
    k = auto_k(values) if clusters == "auto" else int(clusters)
    labels, _, k = kmeans_1d(values, k)
    desc = [k - 1 - l for l in labels]  # 0 = major
    out = []
    for c in range(k):
        members = [i for i, l in enumerate(desc) if l == c]
        xs = [values[i] for i in members]
        mean = sum(xs) / len(xs)
        sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / len(xs))
        out.append({"index": c, "joints": members, "energy": mean, "stddev": sd})
    return desc, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--energy", default="rotvec", choices=["rotvec", "euler", "paper", "all"])
    ap.add_argument("--normalize", default="per-second", choices=["per-second", "none", "all"])
    ap.add_argument("--clusters", default="auto")
    ap.add_argument("--limits")
    args = ap.parse_args()
    with open(args.file, "rb") as f:
        text = f.read().decode("latin-1")
    joints, frames, frame_time, rows = parse_bvh(text)
    limits = read_limits(args.limits) if args.limits else {}

    def analyze(mode, normalize):
        height, js = energies(joints, frames, frame_time, rows, mode, normalize, limits)
        desc, clusters = group([j["energy"] for j in js], args.clusters)
        for j, c in zip(js, desc):
            j["cluster"] = c
        return {"frames": frames, "frame_time": frame_time, "height": height, "joints": js,
                "clusters": clusters, "k": len(clusters)}

    if args.energy == "all" or args.normalize == "all":
        modes = ["rotvec", "euler", "paper"] if args.energy == "all" else [args.energy]
        norms = ["per-second", "none"] if args.normalize == "all" else [args.normalize]
        result = {m + " " + n: analyze(m, n) for m in modes for n in norms}
    else:
        result = analyze(args.energy, args.normalize)
    json.dump(result, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
