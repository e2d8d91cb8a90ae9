"""The vpgmm formats (formats/README.md: the unit; photons.md, gmm.md, gmm-tree.md, beams.md)."""
import os
import shlex
import sys
import zlib

import numpy as np

MAGIC = {
    b"\x89VPH\r\n\x1a\n": "photons",
    b"\x89VGM\r\n\x1a\n": "gmm",
    b"\x89VGT\r\n\x1a\n": "gmm-tree",
    b"\x89VBM\r\n\x1a\n": "beams",
}
MAGIC_OF = {kind: magic for magic, kind in MAGIC.items()}
NONE = 0xFFFFFFFF  # a tree leaf's child links, the root's parent link
FLAG_SURFACE = 1   # photon flags bit 0: a hit on a surface, not a scattering event in a medium
FLAG_CAUSTIC = 2   # bit 1: a specular bounce before this event
BEAM_FLAG_GRID = 4  # beams flags bit 2 (beams 1.1): in a grid medium, coefficients at density 1 (beams.md)

_GAUSS = [("power", "<f4", 3), ("mean", "<f4", 3), ("cov", "<f4", 6), ("weight", "<f4")]
_NODE = [("box_min", "<f4", 3), ("box_max", "<f4", 3), ("left", "<u4"), ("right", "<u4"), ("parent", "<u4")]
# The lobes as stored (gmm.md 1.1: the direct fraction, then the direct and the scattered lobe,
# each kappa, octahedral mean direction, alpha) and as read (index 0 direct, 1 scattered).
_ONE_LOBE = np.dtype([("kappa", "<f4"), ("oct", "<u2", 2), ("alpha", "<u2")])
_LOBE_STORED = [("lobe_direct_u16", "<u2"), ("lobes", _ONE_LOBE, 2)]
_LOBE = [("lobe_direct", "<f4"), ("lobe_kappa", "<f4", 2), ("lobe_mu", "<f4", (2, 3)), ("lobe_alpha", "<f4", 2)]
PHOTON_DTYPE = np.dtype([("pos", "<f4", 3), ("power", "<f4", 3), ("dir", "<f4", 3),
                         ("depth", "<u2"), ("flags", "<u2")])
GMM_DTYPE = np.dtype(_GAUSS + _LOBE)
TREE_DTYPE = np.dtype(_GAUSS + _NODE + _LOBE)
# Record layouts per kind: the 1.0 record, then the 1.1 record that appends the lobe.
_STORED = {"gmm": (np.dtype(_GAUSS), np.dtype(_GAUSS + _LOBE_STORED)),
           "gmm-tree": (np.dtype(_GAUSS + _NODE), np.dtype(_GAUSS + _NODE + _LOBE_STORED))}
BEAM_DTYPE = np.dtype([("start", "<f4", 3), ("dir", "<f4", 3), ("length", "<f4"), ("power", "<f4", 3),
                       ("sigma_s", "<f4", 3), ("sigma_t", "<f4", 3), ("depth", "<u2"), ("flags", "<u2"),
                       ("medium", "<u4")])
DTYPES = {"photons": PHOTON_DTYPE, "gmm": GMM_DTYPE, "gmm-tree": TREE_DTYPE, "beams": BEAM_DTYPE}
_KEY_CHARS = frozenset(b"abcdefghijklmnopqrstuvwxyz0123456789_.-")


class FormatError(Exception):
    """The bytes break the spec (the message says which rule)."""


def _u(data, off, n):
    return int.from_bytes(data[off:off + n], "little")


def parse_metadata(text):
    """key=value lines (formats/README.md "Metadata") as a list of (key, value) pairs, in order."""
    entries = []
    if text and not text.endswith(b"\n"):
        raise FormatError("metadata not newline-terminated")
    for line in text.split(b"\n")[:-1] if text else []:
        key, sep, value = line.partition(b"=")
        if not sep or not 1 <= len(key) <= 64 or any(c not in _KEY_CHARS for c in key) \
                or b"\r" in line or b"\0" in line:
            raise FormatError("bad metadata line %r" % line)
        entries.append((key.decode(), value.decode("utf-8")))
    return entries


class _Data:
    """What every file has: its kind, format version and metadata ((key, value) pairs)."""
    kind = None

    def __init__(self, meta, version):
        self.meta = meta
        self.version = version

    def get(self, key, default=None):
        """The first value of a metadata key (keys may repeat, e.g. `pg`)."""
        return next((v for k, v in self.meta if k == key), default)

    def provenance(self):
        """The `pg` chain, oldest first, as (tool, version, command line) triples."""
        return [tuple(v.split("\t", 2)) for k, v in self.meta if k == "pg"]

    def __repr__(self):
        return "<vpgmm %s %s>" % (self.kind, self._summary())


class Batch:
    """One unit of a photon file: its photons, emitted paths and the run's metadata."""

    def __init__(self, photons, paths, meta, version):
        self.photons, self.paths, self.meta, self.version = photons, paths, meta, version


class Photons(_Data):
    kind = "photons"

    def __init__(self, batches):
        super().__init__(batches[0].meta, batches[0].version)
        self.batches = batches
        self.photons = np.concatenate([b.photons for b in batches]) if batches else \
            np.zeros(0, PHOTON_DTYPE)
        self.paths = sum(b.paths for b in batches)

    def flux(self):
        """Each photon's RGB flux [W]: stored power / emitted paths of the whole file."""
        return self.photons["power"].astype(np.float64) / max(self.paths, 1)

    def _summary(self):
        return "%d photons, %d batches, %d paths" % (len(self.photons), len(self.batches), self.paths)


class Beams(_Data):
    """A photon-beams file: .beams (structured array, BEAM_DTYPE), .paths, .batches."""
    kind = "beams"

    def __init__(self, batches):
        super().__init__(batches[0].meta if batches else [], batches[0].version if batches else (1, 0))
        self.batches = batches
        self.beams = np.concatenate([b.photons for b in batches]) if batches else np.zeros(0, BEAM_DTYPE)
        self.paths = sum(b.paths for b in batches)

    def flux(self):
        """Power at each beam's start in W (stored power / emitted paths), (n, 3) float64."""
        return self.beams["power"].astype(np.float64) / max(self.paths, 1)

    def _summary(self):
        return "%d beams, %d batches, %d paths" % (len(self.beams), len(self.batches), self.paths)


def _check_beams(b, paths):
    f = np.concatenate([b["start"], b["dir"], b["length"][:, None], b["power"], b["sigma_s"], b["sigma_t"]],
                       axis=1)
    if not np.all(np.isfinite(f)):
        raise FormatError("bad beam: non-finite value")
    if np.any(b["length"] < 0) or np.any(b["power"] < 0) or np.any(b["sigma_s"] < 0):
        raise FormatError("bad beam: negative length, power or scattering")
    if np.any(b["sigma_t"] < b["sigma_s"]):
        raise FormatError("bad beam: extinction below scattering")
    if np.any(np.abs(np.linalg.norm(b["dir"].astype(np.float64), axis=1) - 1) > 1e-3):
        raise FormatError("direction not unit")
    if len(b) and paths == 0:
        raise FormatError("beams without paths")


class GMM(_Data):
    kind = "gmm"

    def __init__(self, gaussians, meta, version):
        super().__init__(meta, version)
        self.gaussians = gaussians

    def density(self, points):
        """rho(x) [W m^-3], RGB, at points of shape (..., 3): sum_s power_s N(x; mean_s, cov_s)."""
        return density(self.gaussians, points)

    def _summary(self):
        return "%d Gaussians" % len(self.gaussians)


class GMMTree(_Data):
    kind = "gmm-tree"

    def __init__(self, nodes, leaf_count, meta, version):
        super().__init__(meta, version)
        self.nodes, self.leaf_count = nodes, leaf_count

    @property
    def leaves(self):
        """The leaves (the fitted Gaussians) come first in the node array."""
        return self.nodes[:self.leaf_count]

    def density(self, points):
        return density(self.leaves, points)

    def _summary(self):
        return "%d nodes, %d leaves" % (len(self.nodes), self.leaf_count)


def _read_unit(data, off):
    """One unit at data[off:]: (kind, version, aux, meta, records), offset after it."""
    if len(data) - off < 48:
        raise FormatError("truncated header")
    kind = MAGIC.get(bytes(data[off:off + 8]))
    if kind is None:
        if bytes(data[off:off + 2]) == b"\x89V":
            raise FormatError("bad magic (damaged line-ending bytes: a text-mode transfer?)")
        raise FormatError("bad magic: not a vpgmm file")
    major, minor = _u(data, off + 8, 2), _u(data, off + 10, 2)
    if major != 1:
        raise FormatError("unsupported major version %d" % major)
    header_bytes, meta_offset, meta_bytes = _u(data, off + 12, 4), _u(data, off + 16, 4), _u(data, off + 20, 4)
    record_bytes = _u(data, off + 24, 4)
    count, aux = _u(data, off + 32, 8), _u(data, off + 40, 8)
    dt = DTYPES[kind]
    if kind in _STORED:  # the longest layout the record holds
        dt = _STORED[kind][1] if record_bytes >= _STORED[kind][1].itemsize else _STORED[kind][0]
    if header_bytes % 8 or not 56 <= header_bytes <= 1 << 20:
        raise FormatError("bad header length")
    if meta_offset < 48 or meta_offset + meta_bytes > header_bytes - 4:
        raise FormatError("metadata outside header")
    if not dt.itemsize <= record_bytes <= 4096:
        raise FormatError("bad record length")
    left = len(data) - off - header_bytes
    if left < 8 or (left - 8) // record_bytes < count:
        raise FormatError("truncated")
    end = off + header_bytes + count * record_bytes + 8
    if zlib.crc32(data[off:off + header_bytes - 4]) != _u(data, off + header_bytes - 4, 4):
        raise FormatError("header crc")
    meta = parse_metadata(bytes(data[off + meta_offset:off + meta_offset + meta_bytes]))
    rec = data[off + header_bytes:end - 8]
    if bytes(data[end - 4:end]) != b"VEND":
        raise FormatError("no VEND tag")
    if zlib.crc32(rec) != _u(data, end - 8, 4):
        raise FormatError("records crc")
    # Known fields are the first bytes of a record; a later minor version's tail is skipped.
    raw = np.frombuffer(rec, dtype=np.uint8).reshape(count, record_bytes)[:, :dt.itemsize]
    records = np.ascontiguousarray(raw).view(dt).reshape(count)
    if kind in _STORED:
        records = _with_lobes(records, DTYPES[kind])
    return (kind, (major, minor), aux, meta, records), end


def _octahedral(e):
    """Unit vectors (n, 3) from octahedral u16 pairs (n, 2) (gmm.md, the record's mu)."""
    u = e.astype(np.float64) / 65535 * 2 - 1
    x, y = u[:, 0], u[:, 1]
    z = 1 - np.abs(x) - np.abs(y)
    sx, sy = np.where(x >= 0, 1.0, -1.0), np.where(y >= 0, 1.0, -1.0)
    fx, fy = (1 - np.abs(y)) * sx, (1 - np.abs(x)) * sy
    x, y = np.where(z < 0, fx, x), np.where(z < 0, fy, y)
    v = np.stack([x, y, z], -1)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _with_lobes(stored, dtype):
    """Records in the read layout: the lobes decoded, or uniform (kappa 0, direct 0) for a 1.0
    record."""
    out = np.zeros(len(stored), dtype)
    for name in stored.dtype.names:
        if name in dtype.names:
            out[name] = stored[name]
    out["lobe_mu"] = (0, 0, 1)
    out["lobe_alpha"] = 1
    if "lobes" in stored.dtype.names and len(stored):
        lobes = stored["lobes"]
        out["lobe_direct"] = stored["lobe_direct_u16"] / 65535.0
        out["lobe_kappa"] = lobes["kappa"]
        out["lobe_mu"] = _octahedral(lobes["oct"].reshape(-1, 2)).reshape(-1, 2, 3)
        out["lobe_alpha"] = lobes["alpha"] / 65535.0
    return out


def _check_gaussians(r):
    floats = np.concatenate([r["power"], r["mean"], r["cov"], r["weight"][:, None]], axis=1)
    if not np.all(np.isfinite(floats)):
        raise FormatError("non-finite value")
    if np.any(r["power"] < 0) or np.any(r["weight"] < 0):
        raise FormatError("negative power or weight")
    if not np.all(np.isfinite(r["lobe_kappa"])) or np.any(r["lobe_kappa"] < 0):
        raise FormatError("lobe concentration negative or not finite")
    if len(r) and np.any(np.linalg.eigvalsh(covariance_matrices(r))[:, 0] <= 0):
        raise FormatError("covariance not positive definite")


def _check_photons(ph, paths):
    f = np.concatenate([ph["pos"], ph["power"], ph["dir"]], axis=1)
    if not np.all(np.isfinite(f)) or np.any(ph["power"] < 0):
        raise FormatError("bad photon")
    if np.any(np.abs(np.linalg.norm(ph["dir"].astype(np.float64), axis=1) - 1) > 1e-3):
        raise FormatError("direction not unit")
    if len(ph) and paths == 0:
        raise FormatError("photons without paths")


def _check_tree(n, leaves):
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


def _bytes_of(source):
    if isinstance(source, (bytes, bytearray, memoryview)):
        return memoryview(source)
    if hasattr(source, "read"):
        return memoryview(source.read())
    if source == "-":
        return memoryview(sys.stdin.buffer.read())
    with open(source, "rb") as f:
        return memoryview(f.read())


def read(source):
    """A photon, GMM or GMM-tree file (kind by magic) as Photons, GMM or GMMTree.

    source: a path, "-" (stdin), a binary file object or bytes. Every check of
    formats/README.md is made; a violation raises FormatError.
    """
    data = _bytes_of(source)
    units, off = [], 0
    while True:
        unit, off = _read_unit(data, off)
        units.append(unit)
        if off == len(data):
            break
        if unit[0] not in ("photons", "beams"):
            raise FormatError("data after the end")
    kinds = {u[0] for u in units}
    if len(kinds) != 1:
        raise FormatError("mixed kinds")
    kind = kinds.pop()
    if kind == "photons":
        batches = [Batch(rec, aux, meta, ver) for _, ver, aux, meta, rec in units]
        p = Photons(batches)
        _check_photons(p.photons, p.paths)
        return p
    if kind == "beams":
        for _, ver, aux, meta, rec in units:
            if len(rec) and aux == 0:
                raise FormatError("beams stored but 0 emitted paths")
        b = Beams([Batch(rec, aux, meta, ver) for _, ver, aux, meta, rec in units])
        _check_beams(b.beams, b.paths)
        return b
    ((_, ver, aux, meta, rec),) = units
    _check_gaussians(rec)
    if kind == "gmm":
        return GMM(rec, meta, ver)
    _check_tree(rec, aux)
    return GMMTree(rec, aux, meta, ver)


def _read_kind(source, cls):
    r = read(source)
    if not isinstance(r, cls):
        raise FormatError("a %s file, expected %s" % (r.kind, cls.kind))
    return r


def read_photons(source):
    return _read_kind(source, Photons)


def read_beams(source):
    return _read_kind(source, Beams)


def read_gmm(source):
    return _read_kind(source, GMM)


def read_tree(source):
    return _read_kind(source, GMMTree)


def covariance_matrices(records):
    """The (n, 3, 3) float64 covariances from the stored upper triangles (xx xy xz yy yz zz)."""
    xx, xy, xz, yy, yz, zz = records["cov"].astype(np.float64).T
    return np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1),
                     np.stack([xz, yz, zz], -1)], -2)


def density(gaussians, points, chunk=1 << 16):
    """rho(x) = sum_s power_s N(x; mean_s, cov_s) [W per unit volume], RGB, at points (..., 3)."""
    pts = np.asarray(points, np.float64)
    shape = pts.shape[:-1]
    pts = pts.reshape(-1, 3)
    cov = covariance_matrices(gaussians)
    inv = np.linalg.inv(cov)
    norm = 1.0 / np.sqrt((2 * np.pi) ** 3 * np.linalg.det(cov))
    mean = gaussians["mean"].astype(np.float64)
    power = gaussians["power"].astype(np.float64)
    out = np.zeros((len(pts), 3))
    # Points in chunks: the (points x Gaussians) table is what takes the memory.
    step = max(1, chunk // max(len(mean), 1))
    for i in range(0, len(pts), step):
        d = pts[i:i + step, None, :] - mean[None, :, :]
        m2 = np.einsum("pki,kij,pkj->pk", d, inv, d)
        out[i:i + step] = (norm * np.exp(-0.5 * m2)) @ power
    return out.reshape(shape + (3,))


def photons_array(pos, power, dir=None, depth=0, flags=0):
    """A PHOTON_DTYPE array from columns: pos (n, 3), power (n, 3) or (n,) (grey), dir
    (n, 3) unit vectors (default +z: what a density fit ignores), depth, flags."""
    pos = np.asarray(pos, np.float32).reshape(-1, 3)
    n = len(pos)
    out = np.zeros(n, PHOTON_DTYPE)
    out["pos"] = pos
    power = np.asarray(power, np.float32)
    out["power"] = power[:, None] if power.ndim == 1 else power
    if dir is None:
        out["dir"] = (0, 0, 1)
    else:
        d = np.asarray(dir, np.float64).reshape(-1, 3)
        out["dir"] = d / np.linalg.norm(d, axis=1, keepdims=True)
    out["depth"], out["flags"] = depth, flags
    return out


def _unit(kind, meta, records, aux):
    text = "".join("%s=%s\n" % (k, v) for k, v in meta).encode("utf-8")
    parse_metadata(text)  # refuse what a reader would refuse
    header_bytes = max(56, (48 + len(text) + 4 + 7) // 8 * 8)
    h = bytearray(header_bytes)
    h[0:8] = MAGIC_OF[kind]
    fields = [(8, 2, 1), (10, 2, 0), (12, 4, header_bytes), (16, 4, 48), (20, 4, len(text)),
              (24, 4, records.dtype.itemsize), (28, 4, 0), (32, 8, len(records)), (40, 8, aux)]
    for off, n, v in fields:
        h[off:off + n] = int(v).to_bytes(n, "little")
    h[48:48 + len(text)] = text
    h[-4:] = zlib.crc32(bytes(h[:-4])).to_bytes(4, "little")
    body = records.tobytes()
    return bytes(h) + body + zlib.crc32(body).to_bytes(4, "little") + b"VEND"


def write_photons(dest, photons, paths, meta=None, batch_size=1 << 20, provenance=True):
    """Write photons (a PHOTON_DTYPE array, see photons_array) as a photon file that
    gmm-init and gmm-fit read.

    paths: light paths emitted to make them (flux = power / paths); for samples of a density,
    the sample count with power = total power / count per sample is the usual choice.
    meta: (key, value) pairs; `units=m` is added when absent, and (provenance) a `pg` line
    naming this package and the Python command line. Batches of
    batch_size photons (the paths are spread over them), written atomically (a temporary file
    beside dest, then a rename); dest may be "-" (stdout) or a binary file object.
    """
    photons = np.asarray(photons)
    if photons.dtype != PHOTON_DTYPE:
        photons = photons.astype(PHOTON_DTYPE)
    paths = int(paths)
    _check_photons(photons, paths)
    meta = list(meta or [])
    if not any(k == "units" for k, _ in meta):
        meta.append(("units", "m"))
    if provenance:
        from . import __version__
        cmd = " ".join(shlex.quote(a) for a in sys.argv) or "python"
        meta.append(("pg", "vpgmm-python\t%s\t%s" % (__version__, cmd.replace("\n", " "))))
    n = len(photons)
    starts = list(range(0, n, batch_size)) or [0]
    chunks = []
    for i, s in enumerate(starts):
        # Paths split like the photons, remainder on the last batch: they sum to `paths`.
        p = paths * min(batch_size, n - s) // n if n else paths
        if i == len(starts) - 1:
            p = paths - sum(c[1] for c in chunks)
        chunks.append((photons[s:s + batch_size], p))
    blob = b"".join(_unit("photons", meta, rec, p) for rec, p in chunks)
    if hasattr(dest, "write"):
        dest.write(blob)
        return
    if dest == "-":
        sys.stdout.buffer.write(blob)
        sys.stdout.buffer.flush()
        return
    tmp = "%s.tmp%d" % (dest, os.getpid())
    try:
        with open(tmp, "wb") as f:
            f.write(blob)
        os.replace(tmp, dest)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

