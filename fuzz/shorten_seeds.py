#!/usr/bin/env python3
"""Writes a short, still valid copy of each BVH file: the hierarchy, then only the first N
frames with the Frames: count changed to match, byte for byte otherwise (line endings kept).
Fuzzing full corpus clips (100 KB - 4 MB each) spends the time re-reading motion rows; short
copies keep every rig, channel layout and number format at a few hundred exec/s.
    shorten_seeds.py OUT_DIR FRAMES FILE...
"""
import hashlib
import os
import re
import sys


def shorten(data: bytes, frames: int):
    lines = data.splitlines(keepends=True)
    for i, line in enumerate(lines):
        m = re.match(rb"(\s*frames:\s*)(\d+)(.*)$", line, re.IGNORECASE | re.DOTALL)
        if m:
            n = min(frames, int(m.group(2)))
            head = lines[:i] + [m.group(1) + str(n).encode() + m.group(3)]
            rows = [l for l in lines[i + 1:] if l.strip()]
            if not rows:
                return None
            return b"".join(head + rows[: 1 + n])  # Frame Time: line, then n rows
    return None


def main():
    out, frames, files = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    os.makedirs(out, exist_ok=True)
    written = 0
    for path in files:
        with open(path, "rb") as f:
            short = shorten(f.read(), frames)
        if short is None:
            continue
        digest = hashlib.md5(path.encode()).hexdigest()[:12]
        name = f"{digest}_short_{os.path.basename(path)}"
        with open(os.path.join(out, name), "wb") as f:
            f.write(short)
        written += 1
    print(f"shorten_seeds: {written} files -> {out}")


if __name__ == "__main__":
    main()
