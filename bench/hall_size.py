#!/usr/bin/env python3
"""Mean error against hall size: halls of SH-furnished rooms (hrad generate hall
--preset SH --rooms RxZ), each solved with the default refinement rule and with
the paper's (--global-epsilon --epsilon 1e-4), scored against its own
path-traced reference (hrad reference, 256 paths a point), and with
--before OLD_HRAD also by another build at its defaults. Each solve's
mean_error and power_error (hrad compare: the mean per-point relative error,
and the reflected light over all points but the lamps', which does not leave
out the reference's noisiest points). Writes OUT/results.json and
OUT/hall_size.svg (no plotting library needed) of --measure.

Usage: bench/hall_size.py HRAD OUT [--grids 1x1,2x2,3x3,4x4,5x5] [--paths 256]
                          [--rules default,paper] [--before OLD_HRAD] [--measure power_error]
Minutes per grid on 2 cores (5x5: about 3 a rule)."""
import argparse
import json
import math
import os
import subprocess
import sys


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def errors(hrad, lit, ref):
    out = json.loads(subprocess.run([hrad, "compare", lit, ref, "--json"], check=True, capture_output=True,
                                    text=True).stdout)
    return {"mean_error": out["mean_error"], "power_error": out["power_error"]}


RULES = {"default": [], "paper": ["--global-epsilon", "--epsilon", "1e-4"], "before": []}
LABELS = {"paper": ("#c33", "paper's rule, epsilon 1e-4"), "before": ("#999", "defaults, the build before"),
          "default": ("#36c", "defaults")}


def measure(hrad, out, grid, paths, rules, before):
    scene = os.path.join(out, "hall_%s.glb" % grid)
    ref = os.path.join(out, "hall_%s.ref.json" % grid)
    run([hrad, "-q", "generate", "hall", "--preset", "SH", "--rooms", grid, "-o", scene])
    run([hrad, "-q", "reference", scene, "-o", ref, "--points", "3000", "--paths", str(paths)])
    rx, rz = (int(n) for n in grid.split("x"))
    result = {"grid": grid, "rooms": rx * rz}
    for rule in rules:
        solver = before if rule == "before" else hrad
        lit = os.path.join(out, "hall_%s.%s.glb" % (grid, rule))
        stats = os.path.join(out, "hall_%s.%s.json" % (grid, rule))
        run([solver, "-q", "solve", scene, "-o", lit, "--stats", stats] + RULES[rule])
        s = json.load(open(stats))
        result[rule] = dict(errors(hrad, lit, ref), links=s["links"], rays=s["rays"], time_s=s["time_s"],
                            absorbed=s.get("absorbed_fraction"))
    return result


def svg(results, path, measure):
    w, h, left, right, top, bottom = 560, 340, 60, 20, 20, 50
    rules = [k for k in ("paper", "before", "default") if k in results[0]]
    xs = [r["rooms"] for r in results]
    ys = [100 * r[k][measure] for r in results for k in rules]
    x0, x1 = 0, max(xs) + 1
    y0, y1 = min(min(ys), 0) - 2, max(max(ys), 0) + 2
    sx = lambda x: left + (x - x0) / (x1 - x0) * (w - left - right)
    sy = lambda y: top + (y1 - y) / (y1 - y0) * (h - top - bottom)
    parts = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
             'font-size="12">' % (w, h), '<rect width="100%" height="100%" fill="white"/>']
    parts.append('<line x1="%g" y1="%g" x2="%g" y2="%g" stroke="#888"/>' % (sx(x0), sy(0), sx(x1), sy(0)))
    for y in range(math.ceil(y0 / 5) * 5, math.floor(y1) + 1, 5):
        parts.append('<text x="%g" y="%g" text-anchor="end">%+d%%</text>' % (left - 6, sy(y) + 4, y))
        parts.append('<line x1="%g" y1="%g" x2="%g" y2="%g" stroke="#eee"/>' % (left, sy(y), w - right, sy(y)))
    for r in results:
        parts.append('<text x="%g" y="%g" text-anchor="middle">%s</text>' % (sx(r["rooms"]), h - bottom + 18, r["grid"]))
    parts.append('<text x="%g" y="%g" text-anchor="middle">rooms (hall of SH rooms)</text>' % ((left + w - right) / 2, h - 8))
    for i, key in enumerate(rules):
        colour, label = LABELS[key]
        pts = " ".join("%g,%g" % (sx(r["rooms"]), sy(100 * r[key][measure])) for r in results)
        parts.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="2"/>' % (pts, colour))
        for r in results:
            parts.append('<circle cx="%g" cy="%g" r="3" fill="%s"/>' % (sx(r["rooms"]), sy(100 * r[key][measure]), colour))
        parts.append('<text x="%g" y="%g" fill="%s">%s</text>' % (left + 10, top + 14 + 16 * i, colour, label))
    parts.append('<text x="14" y="%g" transform="rotate(-90 14 %g)" text-anchor="middle">%s against the '
                 'reference</text>' % ((top + h - bottom) / 2, (top + h - bottom) / 2, measure.replace("_", " ")))
    parts.append("</svg>")
    open(path, "w").write("\n".join(parts) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("hrad")
    ap.add_argument("out")
    ap.add_argument("--grids", default="1x1,2x2,3x3,4x4,5x5")
    ap.add_argument("--paths", type=int, default=256)
    ap.add_argument("--rules", default="default,paper", help="of default, paper, before")
    ap.add_argument("--before", help="another hrad build, solved at its defaults as the rule 'before'")
    ap.add_argument("--measure", default="power_error", choices=("power_error", "mean_error"))
    ap.add_argument("--plot-only", action="store_true", help="draw OUT/hall_size.svg from OUT/results.json")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.plot_only:
        svg(json.load(open(os.path.join(a.out, "results.json"))), os.path.join(a.out, "hall_size.svg"), a.measure)
        return
    rules = a.rules.split(",")
    if "before" in rules and not a.before:
        ap.error("the rule 'before' needs --before OLD_HRAD")
    results = []
    for grid in a.grids.split(","):
        r = measure(a.hrad, a.out, grid, a.paths, rules, a.before)
        print("%s: %s" % (grid, ", ".join("%s %+.1f%% (power %+.1f%%)" % (k, 100 * r[k]["mean_error"],
                                                                        100 * r[k]["power_error"]) for k in rules)),
              file=sys.stderr)
        results.append(r)
        json.dump(results, open(os.path.join(a.out, "results.json"), "w"), indent=1)
    svg(results, os.path.join(a.out, "hall_size.svg"), a.measure)


if __name__ == "__main__":
    main()
