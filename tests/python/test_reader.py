"""The independent Python reader (vpgmm_read.py, written from formats/ alone) against the C++
writer: fixtures written by tests/progs/make-fixtures, values compared with gmm-info --dump json,
the worked hex examples in formats/*.md compared byte for byte with the writer's output."""
import json
import os
import re
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import vpgmm_read as vr  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))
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
    p = vr.read("photons-a.photons")
    d = dump("photons-a.photons")
    cpp = [ph for b in d["batches"] for ph in b["photons"]]
    check(len(p["photons"]) == len(cpp), "photon count matches")
    check(np.array_equal(p["photons"]["pos"], np.array([c["pos"] for c in cpp], np.float32)), "photon positions match")
    check(np.array_equal(p["photons"]["power"], np.array([c["power"] for c in cpp], np.float32)), "photon powers match")
    check(np.array_equal(p["photons"]["dir"], np.array([c["dir"] for c in cpp], np.float32)), "photon directions match")
    check(list(p["photons"]["depth"]) == [c["depth"] for c in cpp], "photon depths match")
    check(list(p["photons"]["flags"]) == [c["flags"] for c in cpp], "photon flags match")
    check(p["paths"] == sum(b["paths"] for b in d["batches"]), "emitted paths match")
    check([list(e) for e in p["meta"]] == d["batches"][0]["metadata"], "photon metadata matches")

    # cat of two photon files is one file with summed paths.
    with open("ab.photons", "wb") as f:
        f.write(open("photons-a.photons", "rb").read() + open("photons-b.photons", "rb").read())
    ab, b = vr.read("ab.photons"), vr.read("photons-b.photons")
    check(ab["paths"] == p["paths"] + b["paths"], "cat sums paths")
    check(len(ab["photons"]) == len(p["photons"]) + len(b["photons"]), "cat concatenates photons")

    # GMM and tree.
    g, dg = vr.read("model.gmm"), dump("model.gmm")
    for field in ("power", "mean", "cov"):
        check(np.array_equal(g["records"][field], np.array([c[field] for c in dg["components"]], np.float32)),
              "gmm %s matches" % field)
    check(np.array_equal(g["records"]["weight"], np.array([c["weight"] for c in dg["components"]], np.float32)),
          "gmm weight matches")
    t, dt = vr.read("tree.gtree"), dump("tree.gtree")
    check(t["leaf_count"] == dt["leaf_count"], "tree leaf count matches")
    for field in ("box_min", "box_max", "mean"):
        check(np.array_equal(t["records"][field], np.array([c[field] for c in dt["nodes"]], np.float32)),
              "tree %s matches" % field)
    links = [(-1 if x == vr.NONE else int(x)) for x in t["records"]["left"]]
    check(links == [c["left"] for c in dt["nodes"]], "tree links match")
    root = t["records"][-1]
    leaves = t["records"][: t["leaf_count"]]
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

    # The worked examples in the specs are the writer's bytes.
    for name, spec in (("tiny.photons", "photons.md"), ("tiny.gmm", "gmm.md"), ("tiny.gtree", "gmm-tree.md")):
        text = open(os.path.join(ROOT, "formats", spec)).read()
        lines = re.findall(r"^[0-9a-f]{8}: ((?:[0-9a-f]{2} ){1,16})", text, re.M)
        spec_bytes = bytes.fromhex("".join(lines).replace(" ", ""))
        check(spec_bytes == open(name, "rb").read(), "%s hex example equals the writer's %s" % (spec, name))
        r = vr.read(name)
        check(r["meta"] == [("units", "m")], "%s example metadata" % spec)

    print("%d failed" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
