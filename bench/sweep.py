#!/usr/bin/env python3
"""Speed against error, one curve per configuration: solves a scene over a
list of refinement thresholds for each configuration (solver and options),
compares each lit result with one reference (hrad reference), and writes a
CSV and a plot of error against time (log axes), per point and per patch.

    python3 bench/sweep.py --scene cornell.glb --out /tmp/sweep \\
        [--epsilons 1e-2,3e-3,1e-3,3e-4,1e-4,3e-5,1e-5] [--points 4000 --paths 16384] \\
        [--reference ref.json] [--configs "standard=;shooting=--algorithm shoot"] \\
        [--patches 4] [--taskset 0] [--hrad build/tools/hrad] [--replot]

--configs: NAME=ARGS pairs separated by ';', ARGS given to every hrad solve
of that curve. The default draws both solvers, each with the lit scene's
direct light gathered at its vertices (the default) and with the leaves'
means (--direct-rays 0), and the standard solver without its near field
(--no-near-field; the leaves' means have none either). --taskset CPU runs every solve pinned to that CPU
(taskset -c), as a one-core peer would be. --replot draws OUT/sweep.csv
again without solving.

The time of a point is the wall time of the whole hrad solve command: the
solve, the lit scene's output (whose direct light gather is part of its
accuracy) and the process's start. CSV columns: config, epsilon, wall_s,
time_s (the solve alone, --stats), output_s, peak_rss_bytes,
mem_total_bytes, links, elements, rms_error, p95_error, max_error,
mean_error, reference_noise, below_noise, patch_rms_error, patch_p95_error,
patch_mean_error, patch_reference_noise. The plot needs matplotlib (Debian: python3-matplotlib);
without it the CSV is still written and the script says so.
"""
import argparse
import csv
import json
import os
import shlex
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_CONFIGS = ("standard=;standard, no near field=--no-near-field;"
                   "standard, leaves' means=--direct-rays 0 --no-near-field;"
                   "shooting=--algorithm shoot;shooting, leaves' means=--algorithm shoot --direct-rays 0")


def run(cmd):
    print("+ " + " ".join(shlex.quote(c) for c in cmd), file=sys.stderr)
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (done.returncode, " ".join(cmd), done.stderr))
    return done.stdout


def parse_configs(text):
    configs = []
    for item in text.split(";"):
        if not item.strip():
            continue
        name, sep, args = item.partition("=")
        if not sep:
            sys.exit("--configs: '%s' is not NAME=ARGS" % item)
        configs.append((name.strip(), shlex.split(args)))
    return configs


def slug(name):
    return "".join(c if c.isalnum() else "_" for c in name)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--out", required=True, help="folder for the lit scenes, stats, CSV and plot")
    ap.add_argument("--epsilons", default="1e-2,3e-3,1e-3,3e-4,1e-4,3e-5,1e-5")
    ap.add_argument("--reference", help="an existing reference (else computed into OUT/reference.json)")
    ap.add_argument("--points", type=int, default=4000)
    ap.add_argument("--paths", type=int, default=16384)
    ap.add_argument("--configs", default=DEFAULT_CONFIGS, help="NAME=ARGS;NAME=ARGS...: one curve each")
    ap.add_argument("--solve-args", default="", help="extra arguments for every hrad solve")
    ap.add_argument("--patches", type=int, default=4, help="per patch: each polygon's points in an N x N grid")
    ap.add_argument("--taskset", help="pin every solve to this CPU list (taskset -c)")
    ap.add_argument("--hrad", default=os.path.join(ROOT, "build", "tools", "hrad"))
    ap.add_argument("--replot", action="store_true", help="only draw OUT/sweep.csv again")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.replot:
        with open(os.path.join(a.out, "sweep.csv")) as f:
            rows = [{k: (v if k == "config" else float(v) if v not in ("True", "False") else v == "True")
                     for k, v in r.items()} for r in csv.DictReader(f)]
        plot(a, rows)
        return
    ref = a.reference or os.path.join(a.out, "reference.json")
    if not a.reference:
        print(run([a.hrad, "-q", "reference", a.scene, "-o", ref, "--points", str(a.points), "--paths", str(a.paths)]),
              file=sys.stderr)
    pin = ["taskset", "-c", a.taskset] if a.taskset else []
    rows = []
    for name, args in parse_configs(a.configs):
        for eps in a.epsilons.split(","):
            lit = os.path.join(a.out, "lit_%s_%s.glb" % (slug(name), eps))
            stats = os.path.join(a.out, "stats_%s_%s.json" % (slug(name), eps))
            start = time.monotonic()
            run(pin + [a.hrad, "-q", "solve", a.scene, "--epsilon", eps, "-o", lit, "--stats", stats] + args +
                shlex.split(a.solve_args))
            wall = time.monotonic() - start
            s = json.load(open(stats))
            e = json.loads(run([a.hrad, "compare", lit, ref, "--json", "--patches", str(a.patches)]))
            row = {"config": name, "epsilon": float(eps), "wall_s": wall, "time_s": s["time_s"],
                   "output_s": s.get("output_s", 0.0), "peak_rss_bytes": s["peak_rss_bytes"],
                   "mem_total_bytes": s["mem_total_bytes"], "links": s["links"], "elements": s["elements"],
                   "rms_error": e["rms_error"], "p95_error": e["p95_error"], "max_error": e["max_error"],
                   "mean_error": e["mean_error"], "reference_noise": e["reference_noise"],
                   "below_noise": e["below_noise"], "patch_rms_error": e["patch_rms_error"],
                   "patch_p95_error": e["patch_p95_error"], "patch_mean_error": e["patch_mean_error"],
                   "patch_reference_noise": e["patch_reference_noise"]}
            rows.append(row)
            print("%-28s epsilon %-6s wall %7.2f s  rms %.4f  p95 %.4f  patch rms %.4f  (noise %.4f)" %
                  (name, eps, wall, row["rms_error"], row["p95_error"], row["patch_rms_error"],
                   row["reference_noise"]), file=sys.stderr)
    path = os.path.join(a.out, "sweep.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(path)
    plot(a, rows)


def plot(a, rows):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found (apt-get install python3-matplotlib): no plot", file=sys.stderr)
        return
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    panels = ((ax[0], "rms_error", "RMS relative error, per point", "reference_noise"),
              (ax[1], "p95_error", "95th percentile, per point", "reference_noise"),
              (ax[2], "patch_rms_error", "RMS relative error, per patch (%d x %d a polygon)" % (a.patches, a.patches),
               "patch_reference_noise"))
    names = []
    for r in rows:
        if r["config"] not in names:
            names.append(r["config"])
    for axis, key, label, noise in panels:
        for name in names:
            curve = [r for r in rows if r["config"] == name]
            axis.loglog([r["wall_s"] for r in curve], [r[key] for r in curve], "o-", label=name)
            for r in curve:
                axis.annotate("%g" % r["epsilon"], (r["wall_s"], r[key]), fontsize=6)
        axis.axhline(rows[0][noise], color="grey", linestyle=":", label="reference noise")
        axis.set_xlabel("wall time of hrad solve -o (s)" + (", pinned to CPU %s" % a.taskset if a.taskset else ""))
        axis.set_ylabel(label)
        axis.grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle("%s: speed against error" % os.path.basename(a.scene))
    fig.tight_layout()
    png = os.path.join(a.out, "sweep.png")
    fig.savefig(png, dpi=110)
    print(png)


if __name__ == "__main__":
    main()
