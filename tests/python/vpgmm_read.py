"""An independent reader of the vpgmm formats, written from formats/*.md alone.

It shares no code with the C++ library: if it agrees with the C++ writer, the specs are
complete enough for a stranger to write a reader. numpy only.
"""
import zlib

import numpy as np

MAGIC = {
    b"\x89VPH\r\n\x1a\n": "photons",
    b"\x89VGM\r\n\x1a\n": "gmm",
    b"\x89VGT\r\n\x1a\n": "gmm-tree",
}
RECORD_BYTES = {"photons": 40, "gmm": 52, "gmm-tree": 88}
NONE = 0xFFFFFFFF

GAUSS = [("power", "<f4", 3), ("mean", "<f4", 3), ("cov", "<f4", 6), ("weight", "<f4")]
DTYPES = {
    "photons": np.dtype([("pos", "<f4", 3), ("power", "<f4", 3), ("dir", "<f4", 3),
                         ("depth", "<u2"), ("flags", "<u2")]),
    "gmm": np.dtype(GAUSS),
    "gmm-tree": np.dtype(GAUSS + [("box_min", "<f4", 3), ("box_max", "<f4", 3),
                                  ("left", "<u4"), ("right", "<u4"), ("parent", "<u4")]),
}


class FormatError(Exception):
    pass


def u(data, off, n):
    return int.from_bytes(data[off:off + n], "little")


def parse_metadata(text):
    entries = []
    if text and not text.endswith(b"\n"):
        raise FormatError("metadata not newline-terminated")
    for line in text.split(b"\n")[:-1] if text else []:
        key, sep, value = line.partition(b"=")
        if not sep or not key or any(c not in b"abcdefghijklmnopqrstuvwxyz0123456789_.-" for c in key):
            raise FormatError("bad metadata line %r" % line)
        entries.append((key.decode(), value.decode("utf-8")))
    return entries


def read_unit(data, off):
    """One unit at data[off:]; returns (unit dict, offset after it)."""
    if len(data) - off < 48:
        raise FormatError("truncated header")
    kind = MAGIC.get(bytes(data[off:off + 8]))
    if kind is None:
        raise FormatError("bad magic")
    major, minor = u(data, off + 8, 2), u(data, off + 10, 2)
    if major != 1:
        raise FormatError("unsupported major version %d" % major)
    header_bytes, meta_offset, meta_bytes = u(data, off + 12, 4), u(data, off + 16, 4), u(data, off + 20, 4)
    record_bytes, flags = u(data, off + 24, 4), u(data, off + 28, 4)
    count, aux = u(data, off + 32, 8), u(data, off + 40, 8)
    if header_bytes % 8 or not 56 <= header_bytes <= 1 << 20:
        raise FormatError("bad header length")
    if meta_offset < 48 or meta_offset + meta_bytes > header_bytes - 4:
        raise FormatError("metadata outside header")
    if not RECORD_BYTES[kind] <= record_bytes <= 4096:
        raise FormatError("bad record length")
    end = off + header_bytes + count * record_bytes + 8
    if end > len(data):
        raise FormatError("truncated")
    if zlib.crc32(data[off:off + header_bytes - 4]) != u(data, off + header_bytes - 4, 4):
        raise FormatError("header crc")
    meta = parse_metadata(bytes(data[off + meta_offset:off + meta_offset + meta_bytes]))
    rec = data[off + header_bytes:end - 8]
    if bytes(data[end - 4:end]) != b"VEND":
        raise FormatError("no VEND tag")
    if zlib.crc32(rec) != u(data, end - 8, 4):
        raise FormatError("records crc")
    # Known fields are the first bytes of a record; skip any later-version tail.
    dt = DTYPES[kind]
    raw = np.frombuffer(bytes(rec), dtype=np.uint8).reshape(count, record_bytes)[:, :dt.itemsize]
    records = np.ascontiguousarray(raw).view(dt).reshape(count)
    return dict(kind=kind, version=(major, minor), flags=flags, aux=aux, meta=meta,
                records=records), end


def check_gaussians(r):
    floats = np.concatenate([r["power"], r["mean"], r["cov"], r["weight"][:, None]], axis=1)
    if not np.all(np.isfinite(floats)):
        raise FormatError("non-finite value")
    if np.any(r["power"] < 0) or np.any(r["weight"] < 0):
        raise FormatError("negative power or weight")
    c = r["cov"].astype(np.float64)
    xx, xy, xz, yy, yz, zz = c.T
    m = np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1), np.stack([xz, yz, zz], -1)], -2)
    if len(m) and np.any(np.linalg.eigvalsh(m)[:, 0] <= 0):
        raise FormatError("covariance not positive definite")


def read(path):
    data = memoryview(open(path, "rb").read())
    units, off = [], 0
    while True:
        unit, off = read_unit(data, off)
        units.append(unit)
        if off == len(data):
            break
        if unit["kind"] != "photons":
            raise FormatError("data after the end")
    kinds = {x["kind"] for x in units}
    if len(kinds) != 1:
        raise FormatError("mixed kinds")
    kind = kinds.pop()
    if kind == "photons":
        ph = np.concatenate([x["records"] for x in units])
        paths = sum(x["aux"] for x in units)
        f = np.concatenate([ph["pos"], ph["power"], ph["dir"]], axis=1)
        if not np.all(np.isfinite(f)) or np.any(ph["power"] < 0):
            raise FormatError("bad photon")
        if np.any(np.abs(np.linalg.norm(ph["dir"].astype(np.float64), axis=1) - 1) > 1e-3):
            raise FormatError("direction not unit")
        if len(ph) and paths == 0:
            raise FormatError("photons without paths")
        return dict(kind=kind, meta=units[0]["meta"], batches=units, photons=ph, paths=paths)
    (unit,) = units
    check_gaussians(unit["records"])
    out = dict(kind=kind, meta=unit["meta"], records=unit["records"])
    if kind == "gmm-tree":
        check_tree(unit["records"], unit["aux"])
        out["leaf_count"] = unit["aux"]
    return out


def check_tree(n, leaves):
    count = len(n)
    if count == 0 and leaves == 0:
        return
    if leaves == 0 or count != 2 * leaves - 1:
        raise FormatError("not a full binary tree")
    if np.any(n["box_min"] > n["box_max"]):
        raise FormatError("inverted box")
    parents = {}
    for i in range(count):
        left, right = int(n["left"][i]), int(n["right"][i])
        if i < leaves:
            if left != NONE or right != NONE:
                raise FormatError("leaf with children")
            continue
        if left >= i or right >= i or left == right:
            raise FormatError("bad child links")
        for c in (left, right):
            if c in parents or n["parent"][c] != i:
                raise FormatError("bad parent link")
            parents[c] = i
            if np.any(n["box_min"][c] < n["box_min"][i]) or np.any(n["box_max"][c] > n["box_max"][i]):
                raise FormatError("box does not contain child")
    if len(parents) != count - 1 or n["parent"][count - 1] != NONE:
        raise FormatError("bad root")
