"""The vpgmm Python package (written from formats/ alone) against the C++ writer: fixtures
written by tests/progs/make-fixtures, values compared with gmm-info --dump json, the worked hex
examples in formats/*.md compared byte for byte with the writer's output; the photon writer
against the C++ reader (gmm-info --validate, gmm-init, gmm-fit).

Tests the source tree's package (python/), or with VPGMM_TEST_INSTALLED=1 the installed one."""
import json
import os
import re
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
# The source tree's package, unless VPGMM_TEST_INSTALLED=1 (the installation test: then the
# installed one, and never the source tree's).
SRC = os.path.dirname(HERE)
if os.environ.get("VPGMM_TEST_INSTALLED") != "1":
    sys.path.insert(0, SRC)
import vpgmm as vr  # noqa: E402
if os.environ.get("VPGMM_TEST_INSTALLED") == "1" and os.path.dirname(os.path.dirname(vr.__file__)) == SRC:
    sys.exit("vpgmm imported from the source tree, not from the installation")
BIN = os.environ.get("BIN_ABS", os.path.join(ROOT, "bin"))
BUILD = os.environ.get("BUILD_ABS", os.path.join(ROOT, "build/release"))
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def dump(path):
    out = subprocess.run([os.path.join(BIN, "gmm-info"), "--dump", "json", path],
                         check=True, capture_output=True).stdout
    return json.loads(out)


def main():
    subprocess.run([os.path.join(BUILD, "progs/make-fixtures"), "."], check=True)
    subprocess.run([os.path.join(BUILD, "progs/make-fixtures"), ".", "--tiny"], check=True)

    # Photons: values, batches, paths.
    print("vpgmm from", os.path.dirname(vr.__file__))
    p = vr.read("photons-a.photons")
    d = dump("photons-a.photons")
    cpp = [ph for b in d["batches"] for ph in b["photons"]]
    check(len(p.photons) == len(cpp), "photon count matches")
    check(np.array_equal(p.photons["pos"], np.array([c["pos"] for c in cpp], np.float32)), "photon positions match")
    check(np.array_equal(p.photons["power"], np.array([c["power"] for c in cpp], np.float32)), "photon powers match")
    check(np.array_equal(p.photons["dir"], np.array([c["dir"] for c in cpp], np.float32)), "photon directions match")
    check(list(p.photons["depth"]) == [c["depth"] for c in cpp], "photon depths match")
    check(list(p.photons["flags"]) == [c["flags"] for c in cpp], "photon flags match")
    check(p.paths == sum(b["paths"] for b in d["batches"]), "emitted paths match")
    check([list(e) for e in p.meta] == d["batches"][0]["metadata"], "photon metadata matches")

    # cat of two photon files is one file with summed paths.
    with open("ab.photons", "wb") as f:
        f.write(open("photons-a.photons", "rb").read() + open("photons-b.photons", "rb").read())
    ab, b = vr.read("ab.photons"), vr.read("photons-b.photons")
    check(ab.paths == p.paths + b.paths, "cat sums paths")
    check(len(ab.photons) == len(p.photons) + len(b.photons), "cat concatenates photons")

    # GMM and tree.
    g, dg = vr.read("model.gmm"), dump("model.gmm")
    for field in ("power", "mean", "cov"):
        check(np.array_equal(g.gaussians[field], np.array([c[field] for c in dg["components"]], np.float32)),
              "gmm %s matches" % field)
    check(np.array_equal(g.gaussians["weight"], np.array([c["weight"] for c in dg["components"]], np.float32)),
          "gmm weight matches")
    check(np.array_equal(g.gaussians["lobe_kappa"], np.array([c["lobe_kappa"] for c in dg["components"]], np.float32)),
          "gmm lobe concentration matches")
    check(np.allclose(g.gaussians["lobe_mu"], np.array([c["lobe_mu"] for c in dg["components"]]), atol=1e-6),
          "gmm lobe direction matches")
    check(np.allclose(g.gaussians["lobe_alpha"], np.array([c["lobe_alpha"] for c in dg["components"]]), atol=1e-7),
          "gmm lobe weight matches")
    check(np.allclose(g.gaussians["lobe_direct"], np.array([c["lobe_direct"] for c in dg["components"]]), atol=1e-7),
          "gmm direct fraction matches")
    t, dt = vr.read("tree.gtree"), dump("tree.gtree")
    check(t.leaf_count == dt["leaf_count"], "tree leaf count matches")
    for field in ("box_min", "box_max", "mean", "lobe_kappa"):
        check(np.array_equal(t.nodes[field], np.array([c[field] for c in dt["nodes"]], np.float32)),
              "tree %s matches" % field)
    check(np.allclose(t.nodes["lobe_mu"], np.array([c["lobe_mu"] for c in dt["nodes"]]), atol=1e-6),
          "tree lobe direction matches")
    links = [(-1 if x == vr.NONE else int(x)) for x in t.nodes["left"]]
    check(links == [c["left"] for c in dt["nodes"]], "tree links match")
    root = t.nodes[-1]
    leaves = t.nodes[: t.leaf_count]
    check(np.allclose(root["power"], leaves["power"].sum(0), rtol=1e-5), "tree root power is the leaves' sum")

    # Corruption is caught by the Python reader too (it checks what the spec says).
    data = bytearray(open("model.gmm", "rb").read())
    for pos in (9, 40, 70, len(data) - 6):
        bad = bytearray(data)
        bad[pos] ^= 0x10
        open("bad.gmm", "wb").write(bad)
        try:
            vr.read("bad.gmm")
            check(False, "flip at %d detected" % pos)
        except vr.FormatError:
            check(True, "flip at %d detected" % pos)

    # The worked examples in the specs (each spec's first hex dump) are the writer's bytes; the
    # GMM and tree specs' second dump is the same record in version 1.0, read as a uniform lobe.
    for name, spec in (("tiny.photons", "photons.md"), ("tiny.gmm", "gmm.md"), ("tiny.gtree", "gmm-tree.md")):
        text = open(os.path.join(ROOT, "formats", spec)).read()
        dumps = [bytes.fromhex("".join(re.findall(r"^[0-9a-f]{8}: ((?:[0-9a-f]{2} ){1,16})", block, re.M))
                               .replace(" ", ""))
                 for block in re.findall(r"```\n((?:[0-9a-f]{8}: .*\n)+)```", text)]
        check(dumps and dumps[0] == open(name, "rb").read(), "%s hex example equals the writer's %s" % (spec, name))
        r = vr.read(name)
        check(r.meta == [("units", "m")], "%s example metadata" % spec)
        if spec == "photons.md":
            continue
        rec = r.gaussians if spec == "gmm.md" else r.nodes
        check(r.version == (1, 1) and list(rec["lobe_kappa"][0]) == [1024, 4]
              and rec["lobe_alpha"][0][1] == np.float32(49151 / 65535) and rec["lobe_alpha"][0][0] == 1
              and rec["lobe_direct"][0] == np.float32(16384 / 65535)
              and np.allclose(rec["lobe_mu"][0], ((0, 0, -1), (1, 0, 0)), atol=1e-4), "%s example lobes" % spec)
        check(len(dumps) == 2, "%s has the version 1.0 example" % spec)
        old = vr.read(dumps[-1])
        orec = old.gaussians if spec == "gmm.md" else old.nodes
        check(old.version == (1, 0) and not orec["lobe_kappa"][0].any() and orec["lobe_direct"][0] == 0
              and np.array_equal(orec["mean"], rec["mean"]),
              "%s 1.0 example reads as a uniform lobe" % spec)

    # Kinds are checked, file objects and bytes read like paths.
    try:
        vr.read_gmm("photons-a.photons")
        check(False, "read_gmm refuses photons")
    except vr.FormatError:
        check(True, "read_gmm refuses photons")
    with open("model.gmm", "rb") as f:
        check(np.array_equal(vr.read(f).gaussians, g.gaussians), "read from a file object")

    # The photon writer: the spec's worked example byte for byte, ...
    tiny = vr.photons_array([(1, 2, -0.5)], [(0.25, 0.5, 1)], [(0, -1, 0)], depth=2, flags=vr.FLAG_CAUSTIC)
    vr.write_photons("tiny-py.photons", tiny, paths=3, provenance=False)
    check(open("tiny-py.photons", "rb").read() == open("tiny.photons", "rb").read(),
          "written tiny photon file equals the C++ writer's")
    # ... several batches that the C++ tools read and fit.
    rng = np.random.default_rng(1)
    centres = np.array([(-1, 0, 0), (1, 0.5, 0), (0, -1, 1)], np.float64)
    n = 30000
    pos = centres[rng.integers(0, 3, n)] + 0.1 * rng.standard_normal((n, 3))
    mine = vr.photons_array(pos, np.full(n, 2.0 / n), rng.standard_normal((n, 3)))
    vr.write_photons("mine.photons", mine, paths=1000, meta=[("scene", "none")], batch_size=7000)
    back = vr.read("mine.photons")
    check(len(back.batches) == 5 and back.paths == 1000, "written photons: 5 batches, paths kept")
    check(np.array_equal(back.photons, mine), "written photons read back")
    check(back.get("scene") == "none" and back.provenance()[0][0] == "vpgmm-python", "written metadata")
    info = subprocess.run([os.path.join(BIN, "gmm-info"), "--validate", "mine.photons"], capture_output=True)
    check(info.returncode == 0, "gmm-info --validate accepts the written photons " + info.stderr.decode())
    dm = dump("mine.photons")
    check(sum(b["paths"] for b in dm["batches"]) == 1000 and len(dm["batches"]) == 5, "gmm-info reads the batches")
    for tool in (["gmm-init", "mine.photons", "-k", "3", "-q", "-o", "mine-init.gmm"],
                 ["gmm-fit", "mine.photons", "--init", "mine-init.gmm", "-q", "-o", "mine.gmm"]):
        r = subprocess.run([os.path.join(BIN, tool[0])] + tool[1:], capture_output=True)
        check(r.returncode == 0, "%s on written photons %s" % (tool[0], r.stderr.decode()))
    fit = vr.read_gmm("mine.gmm")
    found = sorted(map(tuple, np.round(fit.gaussians["mean"].astype(np.float64), 1)))
    check(np.allclose(found, sorted(map(tuple, centres)), atol=0.05), "the fit finds the three blobs: %s" % found)
    total = mine["power"].astype(np.float64).sum(0) / 1000
    check(np.allclose(fit.gaussians["power"].sum(0), total, rtol=1e-3), "the fit carries the photons' flux")

    # density(): the spec's one-component example at its mean, and its integral is its power.
    one = vr.read_gmm("tiny.gmm")
    cov = vr.covariance_matrices(one.gaussians)[0]
    peak = one.density(one.gaussians["mean"][0])
    check(np.allclose(peak, one.gaussians["power"][0] / np.sqrt((2 * np.pi) ** 3 * np.linalg.det(cov)), rtol=1e-6),
          "density at the mean")
    h = 0.1
    axes = [np.arange(m - 6, m + 6, h) for m in one.gaussians["mean"][0]]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    check(np.allclose(one.density(grid).sum((0, 1, 2)) * h ** 3, one.gaussians["power"][0], rtol=1e-3),
          "density integrates to the power")

    print("%d failed" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
