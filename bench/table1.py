#!/usr/bin/env python3
"""Table 1 of Granier & Drettakis (GI 1999) from real hrad runs.

For each hall preset it generates the scene, solves it under /usr/bin/time -v,
reads the solver's --stats JSON and time's peak resident set size, and prints
a Markdown table laid out like the paper's Table 1, the paper's own figures
beside it, and the exact commands it ran. Python 3 standard library only.

    python3 bench/table1.py --presets SH,MH --out /tmp/t1 --json /tmp/t1/table1.json

See bench/README.md for what each row means. This is a benchmark, not a test:
it asserts nothing, it measures.
"""

import argparse
import datetime
import hashlib
import json
import os
import platform
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

MIB = float(1 << 20)
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIME_BIN = "/usr/bin/time"
KNOWN_PRESETS = ("SH", "MH", "CH", "XL", "XXL")

# The paper's Table 1 ("standard" HRC reference solutions, 1999 hardware), verbatim.
PAPER = {
    "SH": {"input polys": "65K", "meminit": "39MB", "memclust": "7MB", "links": "3.5M", "polysub": "137K",
           "memhier": "23MB", "memlink": "94MB", "time": "1h30mn", "memtot": "156MB"},
    "MH": {"input polys": "169K", "meminit": "77MB", "memclust": "15MB", "links": "7.5M", "polysub": "203K",
           "memhier": "40MB", "memlink": "202MB", "time": "4h07mn", "memtot": "320MB"},
    "CH": {"input polys": "676K", "meminit": "309MB", "memclust": "59MB", "links": "4.4M", "polysub": "2.5M",
           "memhier": "500MB", "memlink": "118MB", "time": "4h15mn", "memtot": "927MB"},
}
PAPER_ROWS = ("input polys", "meminit", "memclust", "links", "polysub", "memhier", "memlink", "time", "memtot")


def log(msg):
    print(f"[table1] {msg}", file=sys.stderr, flush=True)


def mb(nbytes):
    return f"{nbytes / MIB:.1f} MB"


def count(n):
    return f"{n:,}"


def duration(seconds):
    """Seconds as the paper writes durations (1h30mn), with seconds kept below an hour."""
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    if h:
        return f"{h}h{m:02d}mn"
    if m:
        return f"{m}mn{sec:02d}s"
    return f"{seconds:.1f}s"


def parse_time_v(text):
    """The fields of GNU time -v output that the table uses."""
    out = {}
    m = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", text)
    if m:
        out["max_rss_bytes"] = int(m.group(1)) * 1024
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\):\s*([\d:.]+)", text)
    if m:
        secs = 0.0
        for part in m.group(1).split(":"):
            secs = secs * 60 + float(part)
        out["wall_s"] = secs
    m = re.search(r"User time \(seconds\):\s*([\d.]+)", text)
    if m:
        out["user_s"] = float(m.group(1))
    m = re.search(r"System time \(seconds\):\s*([\d.]+)", text)
    if m:
        out["system_s"] = float(m.group(1))
    m = re.search(r"Percent of CPU this job got:\s*(\d+)%", text)
    if m:
        out["cpu_percent"] = int(m.group(1))
    m = re.search(r"Exit status:\s*(-?\d+)", text)
    if m:
        out["exit_status"] = int(m.group(1))
    return out


def run(cmd, timeout):
    """Runs cmd in its own process group; on timeout kills the whole group
    (so that hrad under /usr/bin/time dies too). Returns (rc or None, stderr, seconds)."""
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
        return proc.returncode, err, time.monotonic() - start
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        return None, err, time.monotonic() - start
    except KeyboardInterrupt:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise


def binary_id(path):
    """sha256 and mtime of the binary, so that a rebuild between presets shows."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    mtime = datetime.datetime.fromtimestamp(os.stat(path).st_mtime).isoformat(timespec="seconds")
    return {"sha256": h.hexdigest(), "mtime": mtime}


def tail(text, lines=15):
    return "\n".join(text.strip().splitlines()[-lines:])


def run_preset(preset, args, out_dir, solve_args):
    glb = os.path.join(out_dir, f"{preset}.glb")
    stats_path = os.path.join(out_dir, f"{preset}.json")
    time_path = os.path.join(out_dir, f"{preset}.time.txt")
    gen_cmd = [args.hrad, "generate", "hall", "--preset", preset, "--seed", "1", "-o", glb]
    solve_cmd = [TIME_BIN, "-v", "-o", time_path, args.hrad, "-q", "solve", glb, "--stats", stats_path] + solve_args
    result = {"preset": preset, "commands": [shlex.join(gen_cmd), shlex.join(solve_cmd)], "status": "ok"}

    log(f"{preset}: generating {glb}")
    rc, err, secs = run(gen_cmd, args.timeout)
    result["generate_s"] = secs
    if rc != 0:
        result["status"] = "generate timed out" if rc is None else f"generate failed (exit {rc})"
        log(f"{preset}: {result['status']}\n{tail(err)}")
        return result

    for stale in (stats_path, time_path):
        if os.path.exists(stale):
            os.remove(stale)
    result["hrad_binary"] = binary_id(args.hrad)
    log(f"{preset}: solving (timeout {args.timeout:g} s)")
    rc, err, secs = run(solve_cmd, args.timeout)
    result["solve_wall_s"] = secs
    if os.path.exists(time_path):
        with open(time_path) as f:
            result["time_v"] = parse_time_v(f.read())
    if rc is None:
        result["status"] = "timed out"
        log(f"{preset}: solve timed out after {args.timeout:g} s")
        return result
    if rc != 0:
        result["status"] = f"solve failed (exit {rc})"
        log(f"{preset}: {result['status']}\n{tail(err)}")
        return result
    with open(stats_path) as f:
        result["stats"] = json.load(f)
    log(f"{preset}: done in {secs:.1f} s")
    return result


def cell(result, row, timeout):
    status = result["status"]
    if status != "ok":
        if row == "time":
            return f"timed out (> {timeout:g} s)" if status == "timed out" else status
        return "—"
    s = result["stats"]
    tv = result.get("time_v", {})
    if row == "input polys":
        return count(s["input_polygons"])
    if row == "meminit":
        return mb(s["mem_init_bytes"])
    if row == "memclust":
        return mb(s["mem_clusters_bytes"])
    if row == "links":
        return count(s["links"])
    if row == "polysub":
        return count(s["elements"])
    if row == "memhier":
        return mb(s["mem_hierarchy_bytes"])
    if row == "memlink":
        return mb(s["mem_links_bytes"])
    if row == "memvis":
        return mb(s["mem_visibility_bytes"])
    if row == "time":
        return f"{s['time_s']:.1f} s ({duration(s['time_s'])})"
    if row == "wall":
        return f"{tv['wall_s']:.1f} s" if "wall_s" in tv else "—"
    if row == "memtot":
        return mb(s["mem_total_bytes"])
    if row == "peak RSS":
        if "max_rss_bytes" not in tv:
            return "—"
        return f"{mb(tv['max_rss_bytes'])} (memtot = {100.0 * s['mem_total_bytes'] / tv['max_rss_bytes']:.0f}%)"
    if row == "iterations":
        return f"{s['iterations']} ({'converged' if s['converged'] else 'not converged'}, residual {s['residual']:.2g})"
    if row == "rays":
        return count(s["rays"])
    raise KeyError(row)


OUR_ROWS = (
    ("input polys", "input polys"),
    ("meminit", "meminit"),
    ("memclust", "memclust"),
    ("links", "links"),
    ("polysub (elements)", "polysub"),
    ("memhier", "memhier"),
    ("memlink", "memlink"),
    ("time", "time"),
    ("memtot", "memtot"),
    ("memvis (Embree BVH, in memtot)", "memvis"),
    ("peak RSS (`/usr/bin/time -v`)", "peak RSS"),
    ("iterations", "iterations"),
    ("visibility rays", "rays"),
    ("process wall clock (load + solve)", "wall"),
)


def md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            m = re.search(r"model name\s*:\s*(.+)", f.read())
            if m:
                cpu = m.group(1).strip()
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            m = re.search(r"MemTotal:\s*(\d+) kB", f.read())
            if m:
                mem = f", {int(m.group(1)) / (1 << 20):.0f} GiB RAM"
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} hardware threads{mem}, {platform.system()} {platform.release()}"


def hrad_version(hrad):
    try:
        return subprocess.run([hrad, "--version"], capture_output=True, text=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def report(results, args, solve_args):
    presets = [r["preset"] for r in results]
    ours = md_table(["hrad (this machine)"] + presets,
                    [[label] + [cell(r, key, args.timeout) for r in results] for label, key in OUR_ROWS])
    paper_presets = [p for p in presets if p in PAPER] or list(PAPER)
    paper = md_table(["paper, Table 1 (1999 machine)"] + paper_presets,
                     [[row] + [PAPER[p][row] for p in paper_presets] for row in PAPER_ROWS])
    commands = [c for r in results for c in r["commands"]]
    extra = shlex.join(solve_args) if solve_args else "none (solver defaults)"
    ids = {r["preset"]: r["hrad_binary"]["sha256"][:12] for r in results if "hrad_binary" in r}
    if len(set(ids.values())) > 1:
        binary = "**the binary changed between presets**: " + ", ".join(f"{p} sha256 {h}" for p, h in ids.items())
    else:
        binary = f"sha256 {next(iter(ids.values()))}" if ids else "sha256 unknown"
    return "\n".join([
        f"## Table 1: standard HRC reference solutions, measured ({datetime.date.today().isoformat()})",
        "",
        ours,
        "",
        "Paper's figures for comparison (Granier & Drettakis, GI 1999, Table 1; measured on 1999 hardware, "
        "so times and absolute sizes are not comparable, only orders of magnitude):",
        "",
        paper,
        "",
        f"MB = 2^20 bytes. hrad: `{hrad_version(args.hrad)}`, copied from {args.hrad_source} ({binary}); machine: {machine()}. "
        f"Extra solver arguments: {extra}. time is the solver's own clock (BVH build + solution, "
        "not scene loading); memtot = meminit + memclust + memhier + memlink + memvis, counted by hrad's pools; "
        "peak RSS is the kernel's, for the whole `hrad solve` process.",
        "",
        "Commands run:",
        "",
        "```sh",
        *commands,
        "```",
    ])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--presets", default="SH,MH", help="comma-separated hall presets (SH, MH, CH; default SH,MH)")
    ap.add_argument("--hrad", default=os.path.join(REPO_ROOT, "build", "tools", "hrad"),
                    help="the hrad binary (default: build/tools/hrad in the repository)")
    ap.add_argument("--out", help="folder for scenes, stats, time logs and the copy of hrad that is run "
                    "(default: a new temporary folder, kept)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds per solve (default 3600)")
    ap.add_argument("--json", help="also write all figures, commands and raw stats to this JSON file")
    ap.add_argument("--solve-args", default="", help='extra arguments passed to hrad solve, e.g. "--epsilon 1e-3"')
    args = ap.parse_args()

    presets = [p.strip().upper() for p in args.presets.split(",") if p.strip()]
    unknown = [p for p in presets if p not in KNOWN_PRESETS]
    if not presets or unknown:
        ap.error(f"unknown preset(s) {', '.join(unknown) or '(none given)'}; known: {', '.join(KNOWN_PRESETS)}")
    args.hrad = os.path.abspath(args.hrad)
    if not os.access(args.hrad, os.X_OK):
        ap.error(f"{args.hrad} is not an executable; build it (ninja -C build hrad) or pass --hrad PATH")
    if not os.access(TIME_BIN, os.X_OK):
        ap.error(f"{TIME_BIN} is missing (GNU time; apt-get install time)")
    if args.timeout <= 0:
        ap.error("--timeout must be positive")
    solve_args = shlex.split(args.solve_args)
    out_dir = os.path.abspath(args.out) if args.out else tempfile.mkdtemp(prefix="hrad-table1-")
    os.makedirs(out_dir, exist_ok=True)
    log(f"output folder {out_dir}")
    # Solve with a private copy of the binary: a rebuild of the tree during a
    # long run would otherwise give presets different binaries.
    args.hrad_source = args.hrad
    pinned = os.path.join(out_dir, "hrad")
    if os.path.abspath(args.hrad) != pinned:
        shutil.copy2(args.hrad, pinned)
        if subprocess.run([pinned, "--version"], capture_output=True).returncode == 0:
            args.hrad = pinned
            log(f"using a copy of {args.hrad_source}: {pinned}")
        else:
            log(f"a copy of {args.hrad_source} does not run; using it in place")

    results = [run_preset(p, args, out_dir, solve_args) for p in presets]
    text = report(results, args, solve_args)
    print(text)

    if args.json:
        doc = {
            "date": datetime.datetime.now().isoformat(timespec="seconds"),
            "hrad": args.hrad,
            "hrad_source": args.hrad_source,
            "hrad_version": hrad_version(args.hrad),
            "machine": machine(),
            "solve_args": solve_args,
            "timeout_s": args.timeout,
            "out_dir": out_dir,
            "mb_bytes": 1 << 20,
            "results": results,
            "paper_table1": PAPER,
            "markdown": text,
        }
        json_dir = os.path.dirname(os.path.abspath(args.json))
        os.makedirs(json_dir, exist_ok=True)
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=2)
            f.write("\n")
        log(f"figures written to {args.json}")
    return 0 if all(r["status"] == "ok" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
