#!/usr/bin/env python3
"""Conformance: other projects' public test files read by tankseg as an independent reader reads them.

For every file of `manifest.json` under `files/` (PDAL, laspy, laz-perf, laz-rs, las-rs, libLAS,
LASzip, lidR, libE57Format's test data, cry-inc/e57, pye57, PCL, loaders.gl, pcd-rs, ply-rs,
plyfile, pyntcloud, Open3D, CloudCompare: see each entry's repo, commit and path), the reference
reading in `reference.jsonl` (`reference.py`: laspy with lazrs or LASzip, plyfile, pye57, and
parsers of its own for PCD, PTX and text, none of them tankseg's) is compared with what
`tankseg convert FILE out.ply` gives:

- the reference reads it: tankseg must give the same number of finite points and the same bounding
  box (to the file's own precision);
- the reference refuses it: tankseg must refuse it too (exit 2, a message), or read it where
  `choices.json` says why that is right;
- tankseg refuses what the reference reads only where `choices.json` says so, and why.

Never a crash (exit 101 or 134), never a hang. Prints a table; exits 1 on any disagreement.

    python3 tests/conformance/check.py [--cli target/release/tankseg] [--only SUBSTRING]

To add files or read them again with the reference, see README.md here.
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def read_ply_doubles(path):
    """The x, y, z of a PLY tankseg wrote (binary little endian): count and finite bbox."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    count = 0
    props = []
    sizes = {"double": 8, "float": 4, "uchar": 1, "ushort": 2, "short": 2, "int": 4, "uint": 4, "char": 1}
    codes = {"double": "d", "float": "f", "uchar": "B", "ushort": "H", "short": "h", "int": "i", "uint": "I", "char": "b"}
    for line in header:
        w = line.split()
        if w[:2] == ["element", "vertex"]:
            count = int(w[2])
        elif w and w[0] == "property":
            props.append((w[1], w[2]))
    fmt = "<" + "".join(codes[t] for t, _ in props)
    stride = sum(sizes[t] for t, _ in props)
    names = [n for _, n in props]
    ix, iy, iz = names.index("x"), names.index("y"), names.index("z")
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    finite = 0
    for rec in struct.iter_unpack(fmt, data[end:end + stride * count]):
        p = (rec[ix], rec[iy], rec[iz])
        if all(math.isfinite(v) for v in p):
            finite += 1
            for a in range(3):
                lo[a] = min(lo[a], p[a])
                hi[a] = max(hi[a], p[a])
    return count, finite, (lo, hi) if finite else None


def close(a, b, extent):
    # tankseg holds positions as f32 from an f64 offset: exact to ~1e-7 of the scan's extent; a
    # LAS file's own scale is coarser than that.
    return abs(a - b) <= 1e-6 * max(extent, 1.0) + 1e-6 * abs(b) + 1e-9


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=os.environ.get("TANKSEG_CLI", "target/release/tankseg"))
    ap.add_argument("--only", default="")
    ap.add_argument("--corpus", default=HERE, help="a folder with manifest.json, reference.jsonl, files/")
    args = ap.parse_args()
    corpus = args.corpus
    manifest = {m["file"]: m for m in json.load(open(os.path.join(corpus, "manifest.json")))}
    reference = {}
    for line in open(os.path.join(corpus, "reference.jsonl")):
        r = json.loads(line)
        reference[r["file"]] = r
    choices = {c["file"]: c for c in json.load(open(os.path.join(HERE, "choices.json")))}
    rows, bad = [], []
    agree = refused_both = chosen = unstored = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in sorted(manifest):
            if args.only not in name:
                continue
            path = os.path.join(corpus, "files", name)
            if not os.path.exists(path):
                unstored += 1
                continue
            ref = reference[name]
            out = os.path.join(tmp, "out.ply")
            try:
                p = subprocess.run([args.cli, "convert", path, out], capture_output=True, text=True, timeout=120)
                code, err = p.returncode, (p.stderr.strip().splitlines() or [""])[-1]
            except subprocess.TimeoutExpired:
                code, err = "hang", "over 120 s"
            choice = choices.get(name)
            if code == 0:
                count, finite, box = read_ply_doubles(out)
                os.remove(out)
                if "refused" in ref:
                    verdict = "read, the reference refuses"
                    ok = choice is not None and choice["tankseg"] == "reads"
                else:
                    ext = 0.0
                    if ref["min"] is not None:
                        ext = max(h - l for l, h in zip(ref["min"], ref["max"]))
                    same_box = (box is None and ref["min"] is None) or (
                        box is not None and ref["min"] is not None
                        and all(close(a, b, ext) for a, b in zip(box[0] + box[1], ref["min"] + ref["max"])))
                    if finite == ref["finite"] and count == finite and same_box:
                        verdict, ok = "agree", True
                    else:
                        verdict = f"differs: {finite} finite of {count} (reference {ref['finite']})"
                        if not same_box:
                            verdict += f", box {box} (reference {ref['min']} {ref['max']})"
                        ok = choice is not None and choice["tankseg"] == "differs"
            elif code == 2:
                if "refused" in ref:
                    verdict, ok = "both refuse", True
                else:
                    verdict = f"refused: {err}"
                    ok = choice is not None and choice["tankseg"] == "refuses"
            else:
                verdict, ok = f"exit {code}: {err}", False
            if ok and verdict == "agree":
                agree += 1
            elif ok and verdict == "both refuse":
                refused_both += 1
            elif ok:
                chosen += 1
            rows.append((name, verdict, ok))
            if not ok:
                bad.append((name, verdict, ref.get("refused") or ref.get("note", "")))
    for name, verdict, ok in rows:
        if verdict != "agree":
            print(f"{'ok ' if ok else 'BAD'} {name}: {verdict}")
    print(f"\n{len(rows)} files: {agree} read as the reference reads them, {refused_both} refused by both, "
          f"{chosen} by a documented choice (choices.json), {len(bad)} disagreeing"
          + (f"; {unstored} listed but not stored here (README.md)" if unstored else ""))
    for name, verdict, ref in bad:
        print(f"  DISAGREES {name}: {verdict}\n    reference: {ref}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
