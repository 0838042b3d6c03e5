#!/usr/bin/env python3
"""Independent reference reader for point-cloud conformance files.

Usage: reference.py FILE...

Prints one JSON line per file:
  {"file", "format", "count", "finite", "min", "max", "note"}
or {"file", "format", "refused": reason} when the reference reader refuses it.

count  : number of points the reference reader yields
finite : how many of them have finite x, y and z
min/max: over the finite points, in the file's real coordinates
         (LAS scale+offset applied; E57 pose applied; PTX 4x4 transform applied);
         null when there is no finite point.

Readers: laspy (+lazrs) for LAS/LAZ, plyfile for PLY, pye57 for E57 (pose applied
here, by named quaternion/translation children), and small parsers written here
for PCD (ascii / binary / binary_compressed with LZF), PTX and XYZ/PTS/CSV/TXT.
"""
import json
import math
import os
import re
import struct
import sys

import numpy as np


class Refused(Exception):
    pass


def summarize(xyz, note, fmt):
    """xyz: (N,3) float64 array."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    ok = np.all(np.isfinite(xyz), axis=1)
    n_fin = int(ok.sum())
    res = {"format": fmt, "count": int(xyz.shape[0]), "finite": n_fin}
    if n_fin:
        f = xyz[ok]
        res["min"] = [float(v) for v in f.min(axis=0)]
        res["max"] = [float(v) for v in f.max(axis=0)]
    else:
        res["min"] = None
        res["max"] = None
    res["note"] = note
    return res


# ----------------------------------------------------------------------------- LAS / LAZ
def read_las(path, fmt):
    import laspy
    backend_note = None
    try:
        las = laspy.read(path, laz_backend=laspy.LazBackend.Lazrs)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # laspy/lazrs refuses (a lazrs panic is a BaseException)
        first = f"laspy+lazrs: {type(e).__name__}: {str(e).strip()[:200]}"
        if not is_laz(path):
            raise Refused(first)
        # second opinion for LAZ: laspy with the LASzip (C++) backend
        try:
            las = laspy.read(path, laz_backend=laspy.LazBackend.Laszip)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as e2:
            raise Refused(f"{first}; laspy+laszip: {type(e2).__name__}: {str(e2).strip()[:200]}")
        backend_note = f"read with laspy+laszip backend because lazrs refused ({first})"
    h = las.header
    xyz = np.column_stack([np.asarray(las.x, dtype=np.float64),
                           np.asarray(las.y, dtype=np.float64),
                           np.asarray(las.z, dtype=np.float64)])
    parts = [f"LAS {h.version.major}.{h.version.minor}", f"point format {h.point_format.id}",
             f"scale {list(map(float, h.scales))}", f"offset {list(map(float, h.offsets))}"]
    try:
        parts.append("compressed" if h.are_points_compressed else "uncompressed")
    except AttributeError:
        pass
    if h.point_count != xyz.shape[0]:
        parts.append(f"header point_count {h.point_count} != read {xyz.shape[0]}")
    extra = [d for d in h.point_format.extra_dimension_names]
    if extra:
        parts.append(f"extra bytes dims {extra}")
    if getattr(las, "evlrs", None):
        parts.append(f"{len(las.evlrs)} EVLRs")
    if backend_note:
        parts.append(backend_note)
    return summarize(xyz, "; ".join(parts), fmt)


def is_laz(path):
    """LAZ = point data format id with bit 7 set (LASzip convention)."""
    with open(path, "rb") as f:
        head = f.read(105)
    return len(head) >= 105 and head[:4] == b"LASF" and bool(head[104] & 0x80)


# ----------------------------------------------------------------------------- PLY
def read_ply(path, fmt):
    from plyfile import PlyData
    try:
        ply = PlyData.read(path)
    except Exception as e:
        raise Refused(f"plyfile: {type(e).__name__}: {e}")
    vert = [el for el in ply.elements if el.name.lower() == "vertex"]
    if not vert:
        raise Refused("plyfile: no vertex element (elements: %s)" % [el.name for el in ply.elements])
    v = vert[0]
    names = [p.name for p in v.properties]
    cols = []
    for axis in "xyz":
        cand = [n for n in names if n == axis] or [n for n in names if n.lower() == axis]
        if not cand:
            raise Refused(f"plyfile: vertex element has no '{axis}' property (properties: {names})")
        cols.append(cand[0])
    data = v.data
    n = len(data)
    xyz = np.empty((n, 3), dtype=np.float64)
    for i, c in enumerate(cols):
        xyz[:, i] = np.asarray(data[c], dtype=np.float64)
    types = {p.name: getattr(p, "val_dtype", "?") for p in v.properties if p.name in cols}
    others = [f"{el.name}({el.count})" for el in ply.elements if el is not v]
    note = f"PLY {'ascii' if ply.text else ('binary_' + ('big' if ply.byte_order == '>' else 'little') + '_endian')}; vertex {n}; xyz types {types}"
    if others:
        note += f"; other elements {others}"
    return summarize(xyz, note, fmt)


# ----------------------------------------------------------------------------- E57
def _e57_pose(header):
    """Return (R 3x3, t 3) from the scan's pose, read by child name."""
    from pye57 import libe57
    R = np.eye(3)
    t = np.zeros(3)
    has_rot = has_tr = False
    node = header.node
    if node.isDefined("pose"):
        pose = node["pose"]
        if pose.isDefined("rotation"):
            r = pose["rotation"]
            q = np.array([r[k].value() for k in ("w", "x", "y", "z")], dtype=np.float64)
            q = q / np.linalg.norm(q)
            w, x, y, z = q
            R = np.array([
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            has_rot = True
        if pose.isDefined("translation"):
            tr = pose["translation"]
            t = np.array([tr[k].value() for k in ("x", "y", "z")], dtype=np.float64)
            has_tr = True
    return R, t, has_rot, has_tr


def read_e57(path, fmt):
    try:
        import pye57
    except Exception as e:
        raise Refused(f"pye57 not importable: {e}")
    try:
        e57 = pye57.E57(path)
    except Exception as e:
        raise Refused(f"pye57: {type(e).__name__}: {e}")
    chunks, notes = [], []
    records = dropped = 0
    try:
        nscan = e57.scan_count
        for i in range(nscan):
            h = e57.get_header(i)
            pf = h.point_fields
            cart = all(f in pf for f in ("cartesianX", "cartesianY", "cartesianZ"))
            sph = all(f in pf for f in ("sphericalRange", "sphericalAzimuth", "sphericalElevation"))
            if not cart and not sph:
                raise Refused(f"scan {i}: neither cartesian nor spherical coordinates (fields {pf})")
            n_rec = h.point_count
            records += n_rec
            if n_rec == 0:  # nothing to read; libE57Format refuses to open a reader on it
                notes.append(f"scan{i}: 0 records, not read")
                continue
            d = e57.read_scan(i, ignore_missing_fields=True, transform=False)
            if cart:
                p = np.column_stack([np.asarray(d["cartesianX"], np.float64),
                                     np.asarray(d["cartesianY"], np.float64),
                                     np.asarray(d["cartesianZ"], np.float64)])
                cs = "cartesian"
            else:
                r = np.asarray(d["sphericalRange"], np.float64)
                az = np.asarray(d["sphericalAzimuth"], np.float64)
                el = np.asarray(d["sphericalElevation"], np.float64)
                p = np.column_stack([r * np.cos(el) * np.cos(az), r * np.cos(el) * np.sin(az), r * np.sin(el)])
                cs = "spherical->cartesian"
            dropped += n_rec - p.shape[0]
            R, t, has_rot, has_tr = _e57_pose(h)
            p = p @ R.T + t
            pose = ("rot" if has_rot else "") + ("+" if has_rot and has_tr else "") + ("trans" if has_tr else "")
            notes.append(f"scan{i}: {cs}, {n_rec} records, pose {pose or 'none'}")
            chunks.append(p)
    except Refused:
        raise
    except Exception as e:
        raise Refused(f"pye57: {type(e).__name__}: {e}")
    xyz = np.concatenate(chunks) if chunks else np.empty((0, 3))
    head = f"{nscan} scan(s), {records} records"
    if dropped:
        head += f", {dropped} dropped for nonzero InvalidState (not counted)"
    return summarize(xyz, "; ".join([head] + notes), fmt)


# ----------------------------------------------------------------------------- PCD
def lzf_decompress(src, out_len):
    out = bytearray()
    i, n = 0, len(src)
    while i < n:
        ctrl = src[i]
        i += 1
        if ctrl < 32:
            ln = ctrl + 1
            if i + ln > n:
                raise Refused("LZF: literal run past end of input")
            out += src[i:i + ln]
            i += ln
        else:
            ln = ctrl >> 5
            ref = len(out) - ((ctrl & 0x1F) << 8) - 1
            if ln == 7:
                if i >= n:
                    raise Refused("LZF: truncated back-reference")
                ln += src[i]
                i += 1
            if i >= n:
                raise Refused("LZF: truncated back-reference")
            ref -= src[i]
            i += 1
            ln += 2
            if ref < 0:
                raise Refused("LZF: back-reference before start of output")
            if ref + ln <= len(out):
                out += out[ref:ref + ln]
            else:
                for k in range(ln):
                    out.append(out[ref + k])
        if len(out) > out_len:
            raise Refused(f"LZF: output exceeds declared uncompressed size {out_len}")
    return bytes(out)


PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8",
             ("I", 1): "<i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8",
             ("U", 1): "<u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8"}


def read_pcd(path, fmt):
    raw = open(path, "rb").read()
    hdr, pos, data_kind = {}, 0, None
    notes = []
    while pos < len(raw):
        nl = raw.find(b"\n", pos)
        end = len(raw) if nl < 0 else nl
        line = raw[pos:end].decode("latin-1").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        toks = line.split()
        key = toks[0].upper()
        if key not in ("VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT",
                       "VIEWPOINT", "POINTS", "DATA"):
            raise Refused(f"PCD: unexpected header line {line[:60]!r} (no/invalid header)")
        if key == "COLUMNS":
            key = "FIELDS"
        hdr[key] = toks[1:]
        if key == "DATA":
            data_kind = toks[1].lower() if len(toks) > 1 else None
            break
    if data_kind is None:
        raise Refused("PCD: no DATA line")
    if "FIELDS" not in hdr or "SIZE" not in hdr or "TYPE" not in hdr:
        raise Refused("PCD: header lacks FIELDS/SIZE/TYPE")
    fields = hdr["FIELDS"]
    nf = len(fields)
    try:
        sizes = [int(s) for s in hdr["SIZE"]]
        counts = [int(c) for c in hdr.get("COUNT", ["1"] * nf)]
    except ValueError:
        raise Refused("PCD: non-integer SIZE/COUNT")
    types = [t.upper() for t in hdr["TYPE"]]
    if not (len(sizes) == len(types) == len(counts) == nf):
        raise Refused(f"PCD: FIELDS/SIZE/TYPE/COUNT lengths differ ({nf},{len(sizes)},{len(types)},{len(counts)})")
    for t, s in zip(types, sizes):
        if (t, s) not in PCD_TYPES:
            raise Refused(f"PCD: unsupported TYPE/SIZE {t}{s}")
    try:
        width = int(hdr["WIDTH"][0]) if "WIDTH" in hdr else None
        height = int(hdr["HEIGHT"][0]) if "HEIGHT" in hdr else 1
        npts = int(hdr["POINTS"][0]) if "POINTS" in hdr else None
    except (ValueError, IndexError):
        raise Refused("PCD: bad WIDTH/HEIGHT/POINTS")
    if npts is None:
        if width is None:
            raise Refused("PCD: neither POINTS nor WIDTH")
        npts = width * height
        notes.append("no POINTS line, used WIDTH*HEIGHT")
    elif width is not None and width * height != npts:
        notes.append(f"WIDTH*HEIGHT {width}*{height} != POINTS {npts}")
    notes.insert(0, f"PCD v{hdr.get('VERSION', ['?'])[0]} DATA {data_kind}; fields {fields}; {width}x{height}")
    lower = [f.lower() for f in fields]
    idx = []
    for axis in "xyz":
        if axis in fields:
            idx.append(fields.index(axis))
        elif axis in lower:
            idx.append(lower.index(axis))
        else:
            raise Refused(f"PCD: no '{axis}' field (fields {fields})")
    for i in idx:
        if counts[i] != 1:
            notes.append(f"field {fields[i]} has COUNT {counts[i]}, first element used")

    body = raw[pos:]
    if data_kind == "ascii":
        # element offsets (in tokens) of each field
        tok_off = np.cumsum([0] + counts)[:-1]
        need = int(sum(counts))
        rows, bad, comma = [], 0, False
        for ln in body.decode("latin-1").splitlines():
            s = ln.strip()
            if not s:
                continue
            if len(rows) >= npts:
                notes.append("extra ascii rows after POINTS ignored")
                break
            toks = s.split()
            if len(toks) < need and "," in s:
                toks = [t for t in re.split(r"[,\s]+", s) if t]
                comma = True
            if len(toks) < need:
                bad += 1
                continue
            try:
                rows.append([float(toks[tok_off[i]]) for i in idx])
            except ValueError:
                bad += 1
        if comma:
            notes.append("comma-separated ascii values (non-standard; accepted here)")
        if bad:
            notes.append(f"{bad} malformed ascii rows skipped")
        if len(rows) != npts:
            notes.append(f"POINTS {npts} but {len(rows)} ascii rows read")
        xyz = np.array(rows, dtype=np.float64).reshape(-1, 3)
        return summarize(xyz, "; ".join(notes), fmt)

    recsize = sum(s * c for s, c in zip(sizes, counts))
    dts = [np.dtype(PCD_TYPES[(t, s)]) for t, s in zip(types, sizes)]
    if data_kind == "binary":
        need = recsize * npts
        if len(body) < need:
            raise Refused(f"PCD binary: {len(body)} data bytes < POINTS*record {npts}*{recsize}")
        if len(body) > need:
            tail = body[need:]
            notes.append(f"{len(tail)} trailing bytes after data" + (" (all zero: page padding)" if not tail.strip(b"\0") else ""))
        byte_off = np.cumsum([0] + [s * c for s, c in zip(sizes, counts)])[:-1]
        arr = np.frombuffer(body[:need], dtype=np.uint8).reshape(npts, recsize) if npts else np.zeros((0, recsize), np.uint8)
        xyz = np.empty((npts, 3), np.float64)
        for k, i in enumerate(idx):
            o = int(byte_off[i])
            xyz[:, k] = np.ascontiguousarray(arr[:, o:o + sizes[i]]).view(dts[i]).reshape(-1).astype(np.float64)
        return summarize(xyz, "; ".join(notes), fmt)

    if data_kind == "binary_compressed":
        if len(body) < 8:
            raise Refused("PCD binary_compressed: missing size words")
        csize, usize = struct.unpack("<II", body[:8])
        comp = body[8:8 + csize]
        if len(comp) < csize:
            raise Refused(f"PCD binary_compressed: compressed size {csize} > {len(comp)} bytes present")
        need = recsize * npts
        if usize != need:
            notes.append(f"uncompressed size {usize} != POINTS*record {need}")
        dec = lzf_decompress(comp, usize) if csize else b""
        if len(dec) != usize:
            raise Refused(f"PCD binary_compressed: LZF gave {len(dec)} bytes, header says {usize}")
        if len(dec) < need:
            raise Refused(f"PCD binary_compressed: {len(dec)} bytes < POINTS*record {need}")
        notes.append(f"compressed {csize} -> {usize} bytes")
        # field-major (structure of arrays) layout
        foff = np.cumsum([0] + [s * c * npts for s, c in zip(sizes, counts)])[:-1]
        xyz = np.empty((npts, 3), np.float64)
        for k, i in enumerate(idx):
            o = int(foff[i])
            blk = np.frombuffer(dec[o:o + sizes[i] * counts[i] * npts], dtype=dts[i]).reshape(npts, counts[i])
            xyz[:, k] = blk[:, 0].astype(np.float64)
        return summarize(xyz, "; ".join(notes), fmt)

    raise Refused(f"PCD: unknown DATA kind {data_kind!r}")


# ----------------------------------------------------------------------------- PTX
def read_ptx(path, fmt):
    lines = open(path, "r", encoding="latin-1").read().splitlines()
    i, n = 0, len(lines)
    pts, notes = [], []
    scans = missing = 0

    def nextline():
        nonlocal i
        while i < n and not lines[i].strip():
            i += 1
        if i >= n:
            return None
        s = lines[i]
        i += 1
        return s

    def floats(s, k, what):
        try:
            v = [float(t) for t in s.split()]
        except ValueError:
            raise Refused(f"PTX scan {scans}: non-numeric {what} line {s[:60]!r}")
        if len(v) < k:
            raise Refused(f"PTX scan {scans}: {what} line has {len(v)} < {k} numbers")
        return v

    while True:
        s = nextline()
        if s is None:
            break
        try:
            cols = int(s.split()[0])
            s2 = nextline()
            rows = int(s2.split()[0]) if s2 is not None else None
        except ValueError:
            raise Refused(f"PTX scan {scans}: bad columns/rows line {s[:60]!r}")
        if rows is None:
            raise Refused(f"PTX scan {scans}: missing rows line")
        for k in range(4):
            s = nextline()
            if s is None:
                raise Refused(f"PTX scan {scans}: truncated scanner pose")
            floats(s, 3, "scanner pose")
        M = np.zeros((4, 4))
        for k in range(4):
            s = nextline()
            if s is None:
                raise Refused(f"PTX scan {scans}: truncated transform")
            M[k] = floats(s, 4, "transform")[:4]
        expected = cols * rows
        got = miss = 0
        chunk = []
        while got < expected:
            s = nextline()
            if s is None:
                break
            v = floats(s, 3, "point")
            got += 1
            if v[0] == 0.0 and v[1] == 0.0 and v[2] == 0.0:
                miss += 1
                continue
            chunk.append(v[:3])
        c = np.array(chunk, np.float64).reshape(-1, 3)
        c = np.hstack([c, np.ones((c.shape[0], 1))]) @ M
        pts.append(c[:, :3])
        missing += miss
        desc = f"scan{scans}: {cols}x{rows}, {got} lines, {miss} missing (0 0 0)"
        if got < expected:
            desc += f", TRUNCATED: header implies {expected} lines"
        notes.append(desc)
        scans += 1
    if scans == 0:
        raise Refused("PTX: no scan")
    xyz = np.concatenate(pts)
    head = f"{scans} scan(s); {missing} missing-return lines excluded from count"
    return summarize(xyz, "; ".join([head] + notes), fmt)


# ----------------------------------------------------------------------------- text
NUM = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.I)


def _toks(s):
    return [t.strip().strip('"').strip("'") for t in re.split(r"[,;\s]+", s.strip()) if t.strip()]


def read_text(path, fmt):
    lines = open(path, "r", encoding="latin-1").read().splitlines()
    notes = []
    cols = [0, 1, 2]
    declared = None
    rows, bad = [], 0
    first = True
    comments = 0
    for ln in lines:
        s = ln.strip()
        if not s:
            continue
        if s.startswith("#") or s.startswith("//"):
            comments += 1
            continue
        t = _toks(s)
        if first:
            first = False
            if fmt == "pts" and len(t) == 1 and re.fullmatch(r"\d+", t[0]):
                declared = int(t[0])
                notes.append(f"PTS count header {declared}")
                continue
            if not all(NUM.match(x) for x in t):
                low = [x.lower() for x in t]
                if all(a in low for a in "xyz"):
                    cols = [low.index(a) for a in "xyz"]
                    notes.append(f"header {t}, xyz columns {cols}")
                    continue
                raise Refused(f"text: first line is not numeric and does not name x, y and z columns: {s[:80]!r}")
        need = max(cols) + 1
        if len(t) < max(3, need) or not all(NUM.match(t[c]) for c in cols):
            bad += 1
            continue
        rows.append([float(t[c]) for c in cols])
    if comments:
        notes.append(f"{comments} comment lines skipped")
    if bad:
        notes.append(f"{bad} non-numeric or short rows skipped")
    if declared is not None and declared != len(rows):
        notes.append(f"declared {declared} != {len(rows)} rows read")
    if not notes:
        notes.append("no header; columns 0,1,2")
    xyz = np.array(rows, np.float64).reshape(-1, 3)
    return summarize(xyz, "; ".join(notes), fmt)


# ----------------------------------------------------------------------------- main
READERS = {"las": read_las, "laz": read_las, "ply": read_ply, "e57": read_e57, "pcd": read_pcd,
           "ptx": read_ptx, "pts": read_text, "xyz": read_text, "csv": read_text, "txt": read_text}


def read_one(path):
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    rec = {"file": path}
    reader = READERS.get(ext)
    try:
        if reader is None:
            raise Refused(f"no reference reader for extension {ext!r}")
        with open(path, "rb") as f:
            if f.read(24).startswith(b"version https://git-lfs"):
                raise Refused("Git LFS pointer, not data")
        rec.update(reader(path, ext))
    except Refused as e:
        rec["format"] = ext
        rec["refused"] = str(e)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # includes pyo3 PanicException from lazrs
        rec["format"] = ext
        rec["refused"] = f"reader raised {type(e).__name__}: {str(e).strip()[:300]}"
    return rec


def main(argv):
    # Each file is read in a child process, so that a reader that aborts the
    # process (e.g. a native panic) is reported as refused instead of killing the run.
    import subprocess
    if argv[:1] == ["--one"]:
        import resource  # keep a runaway reader (e.g. a garbage VLR count) from eating the machine
        lim = 6 * 1024 ** 3
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
        print(json.dumps(read_one(argv[1])), flush=True)
        return
    import time
    for path in argv:
        t0 = time.time()
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "--one", path],
                           capture_output=True, text=True, timeout=600)
        sys.stderr.write(f"{time.time() - t0:.2f}s {path}\n")
        out = [l for l in p.stdout.splitlines() if l.startswith("{")]
        if p.returncode == 0 and out:
            print(out[-1], flush=True)
        else:
            err = (p.stderr.strip().splitlines() or [""])
            msg = next((l for l in err if "panicked" in l or "Error" in l), err[-1])
            print(json.dumps({"file": path, "format": os.path.splitext(path)[1].lower().lstrip("."),
                              "refused": f"reader process died (exit {p.returncode}): {msg.strip()[:300]}"}),
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
