#!/usr/bin/env python3
"""The curves and the headline of tests/bench/bench_time_to_error.sh (issue 14).

time_to_error.py DATA.tsv NAME REF_RELMSE PLOT.png
time_to_error.py mean SEEDS.tsv     (prints the DATA row of one point, the mean over its seeds)

DATA: one row per point (method BRE|GMM|AUTO|beams, size N|K|cap|N, photons, wall_s, cpu_s,
relmse, stages, seeds, relmse_min, relmse_max): the means over the photon seeds of the point
(TTE_SEEDS), each number in stages averaged too, and the range of relMSE over the seeds.
SEEDS: one row per seed of one point, the seed then the first seven columns of DATA, no header. At each error BRE reaches with 300K, 1M, 4M and 16M photons, GMM's time to
the same error is interpolated log-log between the two GMM points that bracket it on GMM's
front (the points better than every cheaper point). At the error of every point of BRE, GMM
and beams, each one's time is interpolated the same way: the ratios beams / GMM and beams /
BRE (> 1: beams are slower). Plain Python: no numpy or matplotlib needed for the numbers.
"""
import math
import re
import shutil
import subprocess
import sys

TARGETS = [300000, 1000000, 4000000, 16000000]


def read(path):
    rows = []
    with open(path) as f:
        next(f)
        for line in f:
            m, size, ph, wall, cpu, e, stages, seeds, e_min, e_max = line.rstrip("\n").split("\t")
            rows.append(dict(method=m, size=int(size), photons=int(ph), wall=float(wall),
                             cpu=float(cpu), e=float(e), stages=stages, seeds=int(seeds),
                             e_min=float(e_min), e_max=float(e_max)))
    return rows


NUMBER = re.compile(r"\d+(?:\.\d+)?")


def mean_text(texts):
    """The numbers of texts that differ only in their numbers, each replaced by its mean with
    as many decimals as its most precise value (an integer mean stays an integer). Texts that
    differ otherwise (a stage that ran for one seed only) give the first seed's, marked."""
    skeletons = {NUMBER.sub("#", t) for t in texts}
    if len(skeletons) != 1:
        return texts[0] + " (seed 1 of several; their stages differ)"
    columns = list(zip(*(NUMBER.findall(t) for t in texts)))
    out = []
    for column in columns:
        decimals = max(len(v.split(".")[1]) if "." in v else 0 for v in column)
        m = sum(float(v) for v in column) / len(column)
        if decimals == 0 and m != round(m):
            decimals = 1
        out.append(f"{m:.{decimals}f}")
    it = iter(out)
    return NUMBER.sub(lambda _: next(it), texts[0])


def mean_row(path):
    """One point's DATA row from its per-seed rows: means of size (K may differ per seed with
    -k auto), photons, times, relMSE and stages; the seed count and relMSE's range."""
    seeds = [line.rstrip("\n").split("\t") for line in open(path) if line.strip()]
    if not seeds or len({s[1] for s in seeds}) != 1:
        sys.exit(f"time_to_error.py mean: {path}: no rows, or rows of different methods")
    n = len(seeds)

    def mean(i):
        return sum(float(s[i]) for s in seeds) / n
    e = [float(s[6]) for s in seeds]
    return "\t".join([seeds[0][1], str(round(mean(2))), str(round(mean(3))), f"{mean(4):.3f}",
                      f"{mean(5):.3f}", format(mean(6), ".6g"), mean_text([s[7] for s in seeds]),
                      str(n), format(min(e), ".6g"), format(max(e), ".6g")])


def front(points, key):
    """Points sorted by time whose error is below every cheaper point's."""
    out = []
    for p in sorted(points, key=lambda p: p[key]):
        if not out or p["e"] < out[-1]["e"]:
            out.append(p)
    return out


def at_error(pts, key, e):
    """(value of key at error e, how): log-log interpolation along a front, or a bound."""
    if not pts:
        return None, "none"
    if e >= pts[0]["e"]:
        return pts[0][key], "bound"   # the cheapest point is already as good: time <= this
    if e < pts[-1]["e"]:
        return None, "not reached"
    for a, b in zip(pts, pts[1:]):
        if b["e"] <= e <= a["e"]:
            if a["e"] == b["e"]:
                return a[key], "interp"
            w = math.log(e / a["e"]) / math.log(b["e"] / a["e"])
            return math.exp(math.log(a[key]) + w * (math.log(b[key]) - math.log(a[key]))), "interp"
    return None, "not reached"


def fmt_n(n):
    return f"{n / 1e6:g}M" if n >= 1000000 else f"{n / 1e3:g}K"


def spread(r):
    """Half the range of relMSE over the seeds, relative to the mean."""
    return f"±{(r['e_max'] - r['e_min']) / 2 / r['e'] * 100:.0f}%" if r["e"] > 0 else "-"


def main():
    if sys.argv[1] == "mean":
        print(mean_row(sys.argv[2]))
        return
    path, name, ref_e, plot = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
    rows = read(path)
    bre = [r for r in rows if r["method"] == "BRE"]
    curves = [(m, [r for r in rows if r["method"] == m]) for m in ("GMM", "AUTO")]
    curves = [(m, pts) for m, pts in curves if pts]
    beams = [r for r in rows if r["method"] == "beams"]
    print(f"\n{name}: curves (relMSE against the reference; minus ref {ref_e:.3g} in brackets)")
    # With more than one seed every number is a mean over them and a column gives the spread.
    seeded = any(r["seeds"] > 1 for r in rows)
    print(f"{'method':<6} {'size':>8} {'photons':>10} {'wall s':>8} {'CPU s':>8} {'relMSE':>10} {'(-ref)':>10}"
          + (f" {'±seeds':>7}" if seeded else "") + "  stages (CPU s)")
    for r in bre + [r for _, pts in curves for r in pts] + beams:
        size = fmt_n(r["size"]) if r["method"] in ("BRE", "beams") else f"K={r['size']}"
        print(f"{r['method']:<6} {size:>8} {r['photons']:>10} {r['wall']:>8.2f} {r['cpu']:>8.2f} "
              f"{r['e']:>10.5f} {r['e'] - ref_e:>10.5f}" + (f" {spread(r):>7}" if seeded else "")
              + f"  {r['stages']}")
    for m, pts in curves:
        ratios(name, m, bre, pts)
    if beams:
        beam_ratios(name, beams, bre, dict(curves).get("GMM", []))
    draw(plot, name, bre, curves + ([("beams", beams)] if beams else []), ref_e)


def ratios(name, m, bre, gmm):
    """The headline: at each BRE error, the time the curve `m` needs, and BRE's over it."""
    print(f"\n{name}: time at equal relMSE, BRE / {m} ({m} interpolated log-log on its front)")
    print(f"{'BRE N':>6} {'relMSE':>9} {'BRE CPU':>8} {m + ' CPU':>8} {'CPU x':>7} {'BRE wall':>9} "
          f"{m + ' wall':>9} {'wall x':>7} {m + ' photons':>12} {'ph/Gaussian':>11}")
    fc, fw = front(gmm, "cpu"), front(gmm, "wall")
    for n in TARGETS:
        b = [r for r in bre if r["size"] == n]
        if not b:
            continue
        b = b[0]
        tc, how = at_error(fc, "cpu", b["e"])
        tw, how_w = at_error(fw, "wall", b["e"])
        ph, _ = at_error(fc, "photons", b["e"])
        # photons per Gaussian at that error: K interpolated the same way
        kk, _ = at_error(fc, "size", b["e"])
        if tc is None:
            print(f"{fmt_n(n):>6} {b['e']:>9.5f} {b['cpu']:>8.2f} {'-':>8} {'not reached (' + m + ' best ' + format(fc[-1]['e'], '.5f') + ')':>30}"
                  if fc else f"{fmt_n(n):>6} no {m} points")
            continue
        pre = ">=" if how == "bound" else ""
        prew = ">=" if how_w == "bound" else ""
        xw = f"{prew}{b['wall'] / tw:.2f}" if tw else "-"
        print(f"{fmt_n(n):>6} {b['e']:>9.5f} {b['cpu']:>8.2f} {tc:>8.2f} {pre + format(b['cpu'] / tc, '.2f'):>7} "
              f"{b['wall']:>9.2f} {(tw or 0):>9.2f} {xw:>7} {('<=' if how == 'bound' else '') + format(ph, '.3g'):>12} "
              f"{ph / kk:>11.0f}")


def beam_ratios(name, beams, bre, gmm):
    """At the error of every point of the three curves, the time each method needs for it
    (log-log along its front; "<=" where its cheapest point is already better, so the time
    is a bound), and the ratios beams / GMM and beams / BRE (> 1: beams are slower)."""
    print(f"\n{name}: time at equal relMSE, beams / GMM and beams / BRE (each interpolated log-log on its front)")
    print(f"{'at':>11} {'relMSE':>9} {'beams CPU':>10} {'GMM CPU':>9} {'BRE CPU':>9} {'beams/GMM':>10} {'beams/BRE':>10} "
          f"{'beams/GMM wall':>14} {'beams/BRE wall':>14}")

    def t(x, how):
        return "-" if x is None else ("<=" if how == "bound" else "") + format(x, ".2f")

    def ratio(a, how_a, b, how_b):
        # a bound on a (a <= value) bounds the ratio from above, a bound on b from below.
        if a is None or b is None:
            return "not reached"
        if how_a == "bound" and how_b == "bound":
            return "?"
        return ("<=" if how_a == "bound" else ">=" if how_b == "bound" else "") + format(a / b, ".2f")

    points = [("BRE " + fmt_n(r["size"]), r) for r in bre] + [(f"GMM K={r['size']}", r) for r in gmm] + \
        [("beams " + fmt_n(r["size"]), r) for r in beams]
    for label, p in sorted(points, key=lambda lp: -lp[1]["e"]):
        e = p["e"]
        (bc, bch), (gc, gch), (rc, rch) = (at_error(front(g, "cpu"), "cpu", e) for g in (beams, gmm, bre))
        (bw, bwh), (gw, gwh), (rw, rwh) = (at_error(front(g, "wall"), "wall", e) for g in (beams, gmm, bre))
        print(f"{label:>11} {e:>9.5f} {t(bc, bch):>10} {t(gc, gch):>9} {t(rc, rch):>9} {ratio(bc, bch, gc, gch):>10} "
              f"{ratio(bc, bch, rc, rch):>10} {ratio(bw, bwh, gw, gwh):>14} {ratio(bw, bwh, rw, rwh):>14}")


TITLES = {"BRE": "BRE (N photons)", "GMM": "GMM, streamed (K Gaussians)",
          "AUTO": "GMM, streamed, -k auto (K chosen)", "beams": "photon beams (of N photons' paths)"}


def point_labels(m, group):
    """BRE and beams by N; GMM by K, and K:G where a point has G photons a Gaussian, well away
    from the most common (the bench's K:G points); AUTO by the K it chose."""
    if m in ("BRE", "beams"):
        return [fmt_n(r["size"]) for r in group]
    ppg = [r["photons"] / r["size"] for r in group]
    usual = sorted(ppg)[(len(ppg) - 1) // 2]
    return [f"{r['size']}:{round(g / 128) * 128}" if m == "GMM" and g > 1.4 * usual else f"{r['size']}"
            for r, g in zip(group, ppg)]


def laid_out(groups):
    """Per method (m, points in CPU order, their labels, the ids of the points on its front):
    what the data file, the labels and both plotters read."""
    out = []
    for m, group in groups:
        g = sorted(group, key=lambda r: r["cpu"])
        out.append((m, g, point_labels(m, g), {id(r) for r in front(g, "cpu")}))
    return out


# Where gnuplot puts a method's labels, in characters from the point (x, y).
LABEL_OFFSETS = {"BRE": (2, -0.9), "GMM": (-1.5, 0.9), "AUTO": (1.5, 0.9), "beams": (2, 0.9)}


def shown_labels(layout, ref_e=0.0, size=(520, 320), char=(6.5, 12.0)):
    """The points of a laid_out() whose labels the plot prints (ids): BRE's first, then each method's front, then
    its other points; a label is left out where its box would overlap one already printed. The
    boxes are estimated as gnuplot draws them at 640 x 440: a plot area of `size` pixels over the
    whole decades the data span, `char` pixels a character, centred at the method's offset."""
    pts = [r for _, g, _, _ in layout for r in g]
    xs = [math.log10(r["cpu"]) for r in pts]
    ys = [math.log10(r["e"]) for r in pts] + ([math.log10(ref_e)] if ref_e > 0 else [])
    px = size[0] / max(1, math.ceil(max(xs)) - math.floor(min(xs)))  # pixels a decade
    py = size[1] / max(1, math.ceil(max(ys)) - math.floor(min(ys)))
    placed, shown = [], set()
    for m, g, labels, on_front in layout:
        ox, oy = LABEL_OFFSETS[m]
        for r, label in sorted(zip(g, labels), key=lambda rl: id(rl[0]) not in on_front):
            box = (math.log10(r["cpu"]) * px + ox * char[0], math.log10(r["e"]) * py + oy * char[1],
                   len(label) * char[0], char[1])
            if all(abs(box[0] - b[0]) >= (box[2] + b[2]) / 2 or abs(box[1] - b[1]) >= (box[3] + b[3]) / 2
                   for b in placed):
                placed.append(box)
                shown.add(id(r))
    return shown


def draw(plot, name, bre, curves, ref_e):
    """Each method's front (what the ratios read) as a line, and all its points; the labels that
    would not print over another (shown_labels; the data file has every label, and 1 where it
    is printed)."""
    dat = plot[:-4] + ".dat"
    layout = laid_out([("BRE", bre)] + curves)
    shown = shown_labels(layout, ref_e)
    with open(dat, "w") as f:
        for m, g, labels, on_front in layout:
            for r, label in zip(g, labels):
                f.write(f"{r['cpu']} {r['e']} {label} {int(id(r) in shown)}\n")
            f.write("\n\n")
            for r in g:
                if id(r) in on_front:
                    f.write(f"{r['cpu']} {r['e']}\n")
            f.write("\n\n")
    marks = {"BRE": 7, "GMM": 5, "AUTO": 9, "beams": 11}
    offsets = {m: f"{ox},{oy}" for m, (ox, oy) in LABEL_OFFSETS.items()}
    lines = []
    for i, (m, _, _, _) in enumerate(layout):
        src = f"'{dat}'" if i == 0 else "''"
        lines.append(f"{src} index {2 * i + 1} using 1:2 with linespoints pt {marks[m]} lc {i + 1} title \"{TITLES[m]}\"")
        lines.append(f"'' index {2 * i} using 1:2 with points pt {marks[m]} lc {i + 1} notitle")
        lines.append(f"'' index {2 * i} using 1:2:($4 > 0 ? stringcolumn(3) : '') with labels offset {offsets[m]} notitle")
    plot_cmd = "plot " + ", \\\n     ".join(lines) + "\n"
    if shutil.which("gnuplot"):
        script = f"""set terminal pngcairo size 640,440 font ',10'
set output '{plot}'
set logscale xy
set xlabel 'total CPU seconds (shoot + init + fit + tree + render), 2 threads'
set ylabel 'relMSE against the reference'
set title '{name}: time to error'
set key top right
set grid
set arrow from graph 0, first {ref_e} to graph 1, first {ref_e} nohead dashtype 2 lc rgb 'gray40'
set label "the reference's own relMSE" at graph 0.02, first {ref_e * 1.15} tc rgb 'gray40'
{plot_cmd}"""
        r = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
        if r.returncode != 0:
            # pngcairo may be missing from a minimal gnuplot build: the plain png terminal.
            r = subprocess.run(["gnuplot"], input=script.replace("pngcairo size 640,440 font ',10'", "png size 640,440"),
                               text=True, capture_output=True)
        print(f"plot: {plot} (gnuplot)" if r.returncode == 0 else f"plot: gnuplot failed: {r.stderr.strip()}")
        return
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot: skipped (neither gnuplot nor matplotlib)")
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for m, g, labels, on_front in layout:
        f = [r for r in g if id(r) in on_front]
        marker = {"BRE": "o", "GMM": "s", "AUTO": "^", "beams": "d"}[m]
        line, = ax.loglog([r["cpu"] for r in f], [r["e"] for r in f], marker + "-", label=TITLES[m])
        ax.loglog([r["cpu"] for r in g], [r["e"] for r in g], marker, color=line.get_color())
        for r, label in zip(g, labels):
            if id(r) in shown:
                ax.annotate(label, (r["cpu"], r["e"]), fontsize=7, textcoords="offset points", xytext=(3, 3))
    if ref_e > 0:
        ax.axhline(ref_e, ls="--", color="gray", label="the reference's own relMSE")
    ax.set_xlabel("total CPU seconds, 2 threads")
    ax.set_ylabel("relMSE against the reference")
    ax.set_title(f"{name}: time to error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.savefig(plot, dpi=100)
    print(f"plot: {plot} (matplotlib)")


if __name__ == "__main__":
    main()
