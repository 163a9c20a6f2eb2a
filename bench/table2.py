#!/usr/bin/env python3
"""Table 2 of Granier & Drettakis (GI 1999): the shooting solver against the
standard one, from real hrad runs.

For each hall preset (or a --scene) it solves with the standard solver and
with `--algorithm shoot` at each budget of --memory, under /usr/bin/time -v,
and prints a Markdown table laid out like the paper's Table 2 with the gains
against the standard run:

    gain_links = 1 - mem_links(shoot) / mem_links(standard)
    gain_hier  = 1 - hier(shoot) / hier(standard)
    gain_mem   = 1 - (links + hier)(shoot) / (links + hier)(standard)
    hier       = mem_hierarchy - mem_polygons    (elements + textures, excluding
                                                  the input polygons' own records)

"excluding initial memory" as the paper's Table 2 (its memhier excludes the
initial polygons; geometry, clusters and the visibility structure are left
out). The polygons' records (an element and its radiosity state, 56 bytes a
polygon for the standard solver; an element and a texture root, 72 for the
shooting one) are printed beside, and "gainmem all" counts them in as
well: the whole of links + hierarchy. With --reference REF.json
(from `hrad reference`) each lit result is also compared (`hrad compare`)
and its RMS error reported beside the standard's. Python 3 standard library
only; a benchmark, it asserts nothing.

    python3 bench/table2.py --presets SH --memory 16MiB,8MiB --out /tmp/t2
    python3 bench/table2.py --scene cornell.glb --memory 400KB --reference ref.json --out /tmp/t2c
"""

import argparse
import json
import os
import shlex
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import table1  # noqa: E402  (its process, time and formatting helpers)

MIB = float(1 << 20)


def log(msg):
    print(f"[table2] {msg}", file=sys.stderr, flush=True)


def solve(args, scene, name, extra):
    stats = os.path.join(args.out, f"{name}.json")
    timing = os.path.join(args.out, f"{name}.time.txt")
    lit = os.path.join(args.out, f"{name}.glb")
    cmd = [table1.TIME_BIN, "-v", "-o", timing, args.hrad, "-q", "solve", scene, "--stats", stats, "-o", lit] + extra
    for stale in (stats, timing):
        if os.path.exists(stale):
            os.remove(stale)
    log(f"{name}: {shlex.join(cmd)}")
    rc, err, secs = table1.run(cmd, args.timeout)
    result = {"name": name, "command": shlex.join(cmd), "status": "ok", "wall_s": secs}
    if rc != 0:
        result["status"] = "timed out" if rc is None else f"failed (exit {rc})"
        log(f"{name}: {result['status']}\n{table1.tail(err)}")
        return result
    with open(stats) as f:
        result["stats"] = json.load(f)
    with open(timing) as f:
        result["time_v"] = table1.parse_time_v(f.read())
    if args.reference:
        cmp_cmd = [args.hrad, "compare", lit, args.reference, "--json"]
        proc = table1.subprocess.run(cmp_cmd, capture_output=True, text=True)
        if proc.returncode == 0:
            result["error"] = json.loads(proc.stdout)
            result["compare_command"] = shlex.join(cmp_cmd)
        else:
            log(f"{name}: compare failed\n{table1.tail(proc.stderr)}")
    log(f"{name}: done in {secs:.1f} s")
    return result


def row(result, standard):
    s = result.get("stats")
    if not s:
        return [result["name"], result["status"]] + [""] * 14
    std = standard.get("stats")

    def hier(x):  # the paper's memhier: without the input polygons' records
        return x["mem_hierarchy_bytes"] - x.get("mem_polygons_bytes", 0)

    def gain(mine, theirs):
        return f"{100.0 * (1.0 - mine / theirs):.0f}%" if std and theirs > 0 else ""

    err = result.get("error", {}).get("rms_error")
    return [
        result["name"],
        table1.mb(s["mem_links_bytes"]),
        table1.mb(hier(s)),
        table1.mb(s.get("mem_polygons_bytes", 0)),
        table1.count(s["links"]),
        table1.count(s["elements"]),
        table1.count(s.get("texture_nodes", 0)),
        gain(s["mem_links_bytes"], std["mem_links_bytes"]) if std else "",
        gain(hier(s), hier(std)) if std else "",
        gain(s["mem_links_bytes"] + hier(s), std["mem_links_bytes"] + hier(std)) if std else "",
        gain(s["mem_links_bytes"] + s["mem_hierarchy_bytes"], std["mem_links_bytes"] + std["mem_hierarchy_bytes"])
        if std else "",
        table1.duration(s["time_s"]),
        table1.mb(s["mem_total_bytes"]),
        table1.mb(s["peak_rss_bytes"]),
        (table1.mb(s["mem_budget_bytes"]) if s.get("mem_budget_bytes") else "none") + " / " +
        table1.mb(s.get("mem_resident_peak_bytes", 0)),
        f"{err:.4f}" if err is not None else "",
    ]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hrad", default=os.path.join(table1.REPO_ROOT, "build", "tools", "hrad"))
    p.add_argument("--presets", default="SH", help="comma-separated hall presets (ignored with --scene)")
    p.add_argument("--scene", help="solve this scene instead of generated halls")
    p.add_argument("--memory", default="", help="comma-separated budgets for the shooting runs, 'none' for a run without one ('' : one run, no budget)")
    p.add_argument("--reference", help="hrad reference JSON of the scene: report RMS errors")
    p.add_argument("--solve-args", default="", help="extra arguments for every solve, e.g. '--epsilon 1e-3'")
    p.add_argument("--out", required=True)
    p.add_argument("--timeout", type=float, default=6 * 3600)
    p.add_argument("--json", help="write all results here")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    extra = shlex.split(args.solve_args)
    scenes = []
    if args.scene:
        scenes.append((os.path.splitext(os.path.basename(args.scene))[0], args.scene))
    else:
        for preset in args.presets.split(","):
            glb = os.path.join(args.out, f"{preset}.glb")
            cmd = [args.hrad, "-q", "generate", "hall", "--preset", preset, "--seed", "1", "-o", glb]
            log(f"{preset}: {shlex.join(cmd)}")
            rc, err, _ = table1.run(cmd, args.timeout)
            if rc != 0:
                log(f"{preset}: generate failed\n{table1.tail(err)}")
                continue
            scenes.append((preset, glb))
    everything = []
    header = ["run", "memlink", "memhier tex", "polygons' records", "links", "polysub", "texture nodes", "gainlink",
              "gainhier", "gainmem", "gainmem all", "time", "memtot", "peak RSS", "budget / resident peak", "RMS error"]
    for name, scene in scenes:
        standard = solve(args, scene, f"{name}-standard", extra)
        runs = [standard]
        for budget in [None if b == "none" else b for b in args.memory.split(",") if b] or [None]:
            label = f"{name}-shoot" + (f"-{budget}" if budget else "")
            runs.append(solve(args, scene, label, extra + ["--algorithm", "shoot"] + (["--memory", budget] if budget else [])))
        everything += runs
        print(f"\n### {name}\n")
        print(table1.md_table(header, [row(r, standard) for r in runs]))
        print("\nCommands:\n")
        for r in runs:
            print(f"    {r['command']}")
    print(f"\nMachine: {table1.machine()}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(everything, f, indent=1)


if __name__ == "__main__":
    main()
