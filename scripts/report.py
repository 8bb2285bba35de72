#!/usr/bin/env python3
"""The speed-vs-error report.

Renders each scene with each strategy for a time budget, several times with different seeds,
against a reference rendered once by the same tracer (cached with its command); sweeps the
guide's settings at equal time; writes a Markdown report with tables, log-log convergence plots
and image crops. scripts/report.sh builds the renderer and calls this; see --help.
"""

import argparse
import csv
import datetime
import math
import os
import platform
import shlex
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "scenes"

# The rows of each scene's table: a label, the strategy and its extra options (the strategies
# without light sampling are far behind on every scene and left out). `nee` comes
# with three roulette start depths, so that a speed-up is measured against the best of them,
# not a weak baseline; "classic" is nee-guided as it was before the guided roulette.
def table_rows_for(quick):
    train = "0.1" if quick else "2"
    return [
        ("nee", "nee", []),
        ("nee rr6", "nee", ["--roulette-depth", "6"]),
        ("nee rr10", "nee", ["--roulette-depth", "10"]),
        ("nee-guided classic", "nee-guided", ["--roulette", "classic", "--learn", "all"]),
        ("nee-guided", "nee-guided", []),
        ("nee-guided fixed share", "nee-guided", ["--fixed-share"]),
        (f"nee-guided train {train} s", "nee-guided", ["--train-time", train]),
        ("nee-guided inverse-variance", "nee-guided", ["--combine", "inverse-variance"]),
        ("nee-guided-pure", "nee-guided-pure", []),
    ]


NEE_ROWS = ["nee", "nee rr6", "nee rr10"]


class Scene:
    def __init__(self, name, scene, width, height, reference_spp, crop, committed=None):
        self.name = name
        self.scene = scene          # what --scene takes
        self.width = width
        self.height = height
        self.reference_spp = reference_spp
        self.crop = crop            # (x, y, w, h) as fractions of the film
        self.committed = committed  # a committed reference at this film, if any


def scenes(quick):
    found = [
        Scene("door", "door", 160, 120, 4096, (0.45, 0.2, 0.4, 0.6),
              ROOT / "examples/references/door.exr"),
        Scene("cornell", "cornell", 128, 128, 4096, (0.1, 0.5, 0.5, 0.5),
              ROOT / "examples/references/cornell.exr"),
        Scene("window", "window", 160, 120, 16384, (0.35, 0.45, 0.5, 0.5),
              ROOT / "examples/references/window.exr"),
    ]
    for name, w, h, spp, crop in [("cornell-box", 128, 128, 4096, (0.1, 0.5, 0.5, 0.5)),
                                  ("veach-ajar", 320, 180, 4096, (0.0, 0.55, 0.5, 0.45)),
                                  ("veach-bidir", 256, 256, 4096, (0.45, 0.45, 0.4, 0.4))]:
        path = SHARED / name / "scene.xml"
        if path.exists():
            found.append(Scene(name, str(path), w, h, spp, crop))
        else:
            print(f"report: {path} is absent: {name} skipped", file=sys.stderr)
    if quick:  # seconds, not minutes: tiny films, the built-in scenes and one shared scene
        found = [s for s in found if s.name in ("door", "cornell", "cornell-box")]
        for s in found:
            s.width, s.height, s.reference_spp, s.committed = 32, 24, 64, None
    return found


def run(command, log=None):
    """Runs a command, echoing it; its stderr (progress, warnings) goes to log."""
    print("+ " + " ".join(shlex.quote(str(c)) for c in command), file=sys.stderr, flush=True)
    with open(log or os.devnull, "w") as err:
        subprocess.run([str(c) for c in command], check=True, stdout=subprocess.DEVNULL,
                       stderr=err)


def reference(args, scene):
    """The scene's reference EXR: committed, cached, or rendered now and cached."""
    if scene.committed and scene.committed.exists():
        return scene.committed, "committed: see examples/references/README.md"
    folder = args.work / "references"
    folder.mkdir(parents=True, exist_ok=True)
    prefix = folder / scene.name
    command = [args.render, "--scene", scene.scene, "--strategy", "nee", "--spp",
               scene.reference_spp, "--seed", 1000, "--width", scene.width, "--height",
               scene.height, "--out", prefix]
    # Recorded with paths relative to the repository, so that the cache survives a move.
    recorded = " ".join(str(c) for c in command[1:]).replace(
        str(SHARED), "../shared/scenes").replace(str(ROOT) + "/", "")
    stamp = prefix.with_suffix(".cmd")
    exr = prefix.with_suffix(".exr")
    if not (exr.exists() and stamp.exists() and stamp.read_text().strip() == recorded):
        run(command, prefix.with_suffix(".log"))
        stamp.write_text(recorded + "\n")
    return exr, "`rlpg-render " + recorded + "`"


def read_csv(path):
    with open(path) as f:
        return [{k: (v if k == "strategy" else float(v)) for k, v in row.items()}
                for row in csv.DictReader(f)]


def render(args, scene, ref, tag, strategy, seconds, seed, extra=()):
    """One timed render; returns its per-pass rows and its image prefix."""
    threads = ["--threads", args.threads] if args.threads else []
    return render_spp(args, scene, ref, tag, strategy, seed,
                      ["--time", seconds, *extra, *threads])


def render_spp(args, scene, ref, tag, strategy, seed, extra):
    """One render with the options in extra (a budget among them)."""
    folder = args.work / scene.name
    folder.mkdir(parents=True, exist_ok=True)
    prefix = folder / f"{tag}-{seed}"
    command = [args.render, "--scene", scene.scene, "--strategy", strategy,
               "--seed", seed, "--width", scene.width, "--height", scene.height,
               "--reference", ref, "--csv", with_suffix(prefix, ".csv"), "--out", prefix,
               *extra]
    run(command, with_suffix(prefix, ".log"))
    return read_csv(with_suffix(prefix, ".csv")), prefix


def in_turns(seeds, items):
    """(seed, item) for every item once per seed, seed by seed, the items in reversed order
    every other seed: the machine's load drifts over minutes, and so falls on every item alike
    instead of on those that ran in a busy stretch."""
    for i, seed in enumerate(seeds):
        for item in items if i % 2 == 0 else items[::-1]:
            yield seed, item


def with_suffix(prefix, suffix):
    """prefix plus suffix: Path.with_suffix would eat a value's decimals ("0.25")."""
    return prefix.parent / (prefix.name + suffix)


def at_time(rows, t):
    """The last pass finished by time t (the first pass if none)."""
    done = [r for r in rows if r["seconds"] <= t * 1.02]
    return done[-1] if done else rows[0]


def bias_z(row, nee_row, reference_spp):
    """|image mean - reference mean| over their combined standard error. The reference is a
    `nee` render of reference_spp samples: its error is the same-seed nee row's scaled by the
    ratio of sample counts."""
    reference_error = nee_row["standard_error"] * math.sqrt(nee_row["spp"] / reference_spp)
    combined = math.hypot(row["standard_error"], reference_error)
    difference = abs(row["mean_luminance"] - row["reference_luminance"])
    return difference / combined if combined > 0 else float("inf")


def median(values):
    values = [v for v in values if not math.isnan(v)]
    return statistics.median(values) if values else float("nan")


def fmt(x, digits=4):
    if isinstance(x, float) and math.isnan(x):
        return "-"
    return f"{x:.{digits}g}"


def convergence_plot(path, title, curves):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.2, 3.6), dpi=110)
    for label, points in curves.items():
        xs = [p[0] for p in points]
        ys = [p[1] for p in points]
        ax.loglog(xs, ys, marker=".", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("relMSE")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def crops(path, scene, images, reference_png):
    """The same region of each image, enlarged, side by side, labelled."""
    from PIL import Image, ImageDraw
    panels = [("reference", reference_png)] + images
    loaded = []
    for label, png in panels:
        im = Image.open(png).convert("RGB")
        x, y, w, h = scene.crop
        box = (int(x * im.width), int(y * im.height), int((x + w) * im.width),
               int((y + h) * im.height))
        part = im.crop(box)
        scale = max(1, 192 // max(1, part.height))
        part = part.resize((part.width * scale, part.height * scale), Image.NEAREST)
        loaded.append((label, part))
    height = max(p.height for _, p in loaded) + 14
    width = sum(p.width for _, p in loaded) + 4 * (len(loaded) - 1)
    sheet = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(sheet)
    x = 0
    for label, part in loaded:
        sheet.paste(part, (x, 14))
        draw.text((x + 2, 1), label, fill="black")
        x += part.width + 4
    sheet.save(path)


def machine():
    model = platform.processor() or "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    memory = ""
    try:
        kib = int(open("/proc/meminfo").readline().split()[1])
        memory = f", {kib / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return f"{model}, {os.cpu_count()} logical cores{memory}, {platform.system()} " \
           f"{platform.release()}"


def compiler(build):
    cache = build / "CMakeCache.txt"
    cxx, flags = "c++", ""
    if cache.exists():
        for line in cache.read_text().splitlines():
            if line.startswith("CMAKE_CXX_COMPILER:"):
                cxx = line.split("=", 1)[1]
            if line.startswith("CMAKE_CXX_FLAGS:") or line.startswith(
                    "CMAKE_CXX_FLAGS_RELEASE:"):
                flags += " " + line.split("=", 1)[1]
    try:
        version = subprocess.run([cxx, "--version"], capture_output=True,
                                 text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        version = cxx
    return version, flags.strip()


SWEEPS = [
    ("roulette", "--roulette", ["classic", "guided"], "guided"),
    ("what Q learns", "--learn", ["all", "unsampled", "mis-weighted"], "mis-weighted"),
    ("weight window width", "--window-width", ["3", "5", "10"], "5"),
    ("copies per split at most", "--max-split", ["1", "2", "4"], "4"),
    ("training seconds", "--train-time", ["0", "1", "2"], "0"),
    ("patch count", "--patches", ["32", "128", "512"], "128"),
    ("states to start from", "--states", ["256", "1024", "4096"], "1024"),
    ("guide memory budget (MiB)", "--guide-memory", ["0", "4", "16", "64"], "16"),
    ("state placement", "--placement", ["surfaces", "box", "hits"], "surfaces"),
    ("lookup", "--lookup", ["exact --guide-memory 0", "cell"], "cell"),
    ("lookup cell size (state spacings)", "--cell-size", ["0.5", "1", "2"], "1"),
    ("learning rate", "--learning-rate", ["0", "0.1", "0.02"], "0"),
    ("update rule", "--rule", ["sarsa", "max"], "sarsa"),
    ("guided share of samples", "--share", ["0.25", "0.5", "0.75", "1"], "0.75"),
    ("guide share per state", "--share", ["0.75 --fixed-share", "0.75"], "0.75"),
    ("conductors guided from alpha", "--min-alpha", ["0.05", "0.3"], "0.05"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--render", required=True, type=Path, help="the rlpg-render binary")
    parser.add_argument("--build", type=Path, help="its build folder (for compiler and flags)")
    parser.add_argument("--out", required=True, type=Path, help="where results.md goes")
    parser.add_argument("--work", type=Path, help="renders and cached references")
    parser.add_argument("--quick", action="store_true", help="seconds, for CI")
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--sweeps-only", action="store_true",
                        help="the sweeps alone, one seed: to choose defaults before a full run")
    parser.add_argument("--sweeps", help="comma-separated sweep labels to run (default: all)")
    args = parser.parse_args()
    args.out = args.out.resolve()
    args.work = (args.work or args.out / "work").resolve()
    figures = args.out / "results"
    figures.mkdir(parents=True, exist_ok=True)

    budgets = [0.25, 0.5, 1.0] if args.quick else [5.0, 10.0, 20.0]
    repeats = [1] if args.quick or args.sweeps_only else [1, 2, 3]
    sweep_seconds = 0.5 if args.quick else 10.0
    sweep_scenes = ["door"] if args.quick else ["door", "veach-ajar"]
    started = datetime.datetime.now(datetime.timezone.utc)

    out = []
    version, flags = compiler(args.build or args.render.parent.parent)
    out += ["# Speed against error", "",
            "Generated by `scripts/report.sh" + (" --quick" if args.quick else "") + "`; do not "
            "edit by hand. Every number in the tables was measured in the run that wrote this "
            "file; the section \"What moved and why\" is docs/results-notes.md, written after "
            "reading a run's tables, and names the run it reads.", "",
            f"- machine: {machine()}",
            f"- compiler: {version}; flags: `{flags}`",
            f"- threads: {args.threads or os.cpu_count()}; date: {started:%Y-%m-%d %H:%M} UTC",
            f"- commit: `{git_commit()}`",
            f"- budgets: {', '.join(fmt(b) for b in budgets)} s; each figure is the median of "
            f"{len(repeats)} run(s) with seeds {', '.join(map(str, repeats))}, run seed by seed "
            "with every row in turn, so that the machine's changing load falls on all rows "
            "alike; a budget reads the last pass finished by then, so times are a little "
            "under it.",
            "- relMSE: mean over pixels of (I - R)^2 / (R^2 + 0.01), and the same without the "
            "0.1% of pixels with the largest error (where a few fireflies own the relMSE); "
            "speed-up: efficiency 1 / (relMSE x time) over that of the best `nee` row (roulette "
            "from bounce 3, 6 or 10) at the same budget; paths per sample: with the copies "
            "splitting made; bias z: the largest over the seeds of |mean - reference mean| over "
            "their combined standard error.",
            "- rows: `nee-guided` runs the defaults (guided roulette and splitting, Q learns what "
            "directions bring beside light samples, by their MIS weights, each state learns its "
            "share of the guide); `nee-guided classic` is it with the classic roulette and Q "
            "learning all radiance, as before; `fixed share` keeps the share at 0.75 everywhere; `train` leaves the passes of its first seconds "
            "out of the image, within the same budget; `inverse-variance` weighs iterations of "
            "2, 4, 8, ... passes by their measured variance instead of counting every pass the "
            "same; ns per vertex: thread CPU time per path vertex.", ""]

    notes = ROOT / "docs" / "results-notes.md"
    if not args.quick and notes.exists():
        out += [notes.read_text().rstrip(), ""]

    goals = {}
    table_rows = table_rows_for(args.quick)
    labels = [label for label, _, _ in table_rows]
    all_scenes = scenes(args.quick)
    for scene in [] if args.sweeps_only else all_scenes:
        ref, ref_command = reference(args, scene)
        results = {label: [] for label in labels}
        prefixes = {}
        for seed, (label, strategy, extra) in in_turns(repeats, table_rows):
            tag = label.replace(" ", "-")
            passes, prefix = render(args, scene, ref, tag, strategy, budgets[-1], seed, extra)
            results[label].append(passes)
            prefixes.setdefault(label, prefix)
        out += [f"## {scene.name} ({scene.width} x {scene.height})", "",
                f"Reference: {ref_command}.", "",
                "| row | budget s | time s | spp | relMSE | relMSE w/o worst 0.1% | efficiency "
                "| speed-up vs best nee | paths per sample | ns per vertex | upkeep share | bias z |",
                "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for budget in budgets:
            def summary(label):
                passes = [at_time(r, budget) for r in results[label]]
                t = median([p["seconds"] for p in passes])
                relmse = median([p["relmse"] for p in passes])
                return {"t": t, "spp": median([p["spp"] for p in passes]), "relmse": relmse,
                        "trimmed": median([p["relmse_trimmed"] for p in passes]),
                        "paths": median([p["branches_per_path"] for p in passes]),
                        "ns": median([p["vertex_nanoseconds"] for p in passes]),
                        "share": median([p["upkeep_share"] for p in passes]),
                        "z": max(bias_z(p, n, scene.reference_spp)
                                 for p, n in zip(passes, nee_passes)),
                        "efficiency": 1.0 / (relmse * t)}
            nee_passes = [at_time(r, budget) for r in results["nee"]]
            summaries = {label: summary(label) for label in labels}
            best_nee = max(NEE_ROWS, key=lambda label: summaries[label]["efficiency"])
            base = summaries[best_nee]
            for label in labels:
                m = summaries[label]
                mark = " (best nee)" if label == best_nee else ""
                out.append(f"| {label}{mark} | {fmt(budget)} | {m['t']:.2f} | {m['spp']:.0f} | "
                           f"{fmt(m['relmse'])} | {fmt(m['trimmed'])} | {fmt(m['efficiency'])} | "
                           f"{fmt(m['efficiency'] / base['efficiency'], 3)}x | "
                           f"{m['paths']:.2f} | {m['ns']:.0f} | {100 * m['share']:.0f}% | "
                           f"{m['z']:.1f} |")
            if budget == budgets[-1]:
                guided = summaries["nee-guided"]
                goals[scene.name] = {
                    "ratio": guided["relmse"] / base["relmse"],
                    "trimmed": guided["trimmed"] / base["trimmed"],
                    "speedup": guided["efficiency"] / base["efficiency"],
                    "share": guided["share"], "best_nee": best_nee,
                    "z": max(summaries[label]["z"] for label in labels)}
        out.append("")
        curves = {}
        for label in labels:
            times = sorted({r["seconds"] for r in results[label][0]})
            grid = [t for i, t in enumerate(times) if i % max(1, len(times) // 24) == 0]
            curves[label] = [(t, median([at_time(r, t)["relmse"] for r in results[label]]))
                             for t in grid]
        plot = figures / f"{scene.name}-convergence.png"
        convergence_plot(plot, scene.name, curves)
        sheet = figures / f"{scene.name}-crops.png"
        reference_png = with_suffix(ref.parent / ref.stem, ".png")
        shown = [label for label in labels if label not in ("nee rr6", "nee rr10")]
        crops(sheet, scene, [(label, with_suffix(prefixes[label], ".png")) for label in shown],
              reference_png if reference_png.exists() else with_suffix(prefixes["nee"], ".png"))
        out += [f"![relMSE against time, {scene.name}](results/{plot.name})", "",
                f"![crops at {fmt(budgets[-1])} s, left to right: reference, "
                f"{', '.join(shown)}](results/{sheet.name})", "",
                f"Crops at {fmt(budgets[-1])} s (seed 1), left to right: reference, "
                f"{', '.join(shown)}.", ""]

    if not args.sweeps_only:
        out += vertex_cost(args, all_scenes, goals)
        out += film_sizes(args, all_scenes, budgets[-1])
    out += ["## Sweeps: what sets the defaults", "",
            f"`nee-guided` for {fmt(sweep_seconds)} s per setting, the others at their defaults; "
            "relMSE is the median over the seeds, memory the guide's.", ""]
    by_name = {s.name: s for s in all_scenes}
    for name in sweep_scenes:
        if name not in by_name:
            continue
        scene = by_name[name]
        ref, _ = reference(args, scene)
        out += [f"### {scene.name}", "",
                "| setting | value | spp | relMSE | guide MiB | upkeep share |",
                "| --- | --- | ---: | ---: | ---: | ---: |"]
        for label, option, values, default in SWEEPS:
            if args.sweeps and label not in args.sweeps.split(","):
                continue
            best = None
            last_passes = {value: [] for value in values}
            for seed, value in in_turns(repeats, values):
                extra = [] if value == "default" else [option, *value.split()]
                rows, _ = render(args, scene, ref, f"sweep{option}{value}", "nee-guided",
                                 sweep_seconds, seed, extra)
                last_passes[value].append(rows[-1])
            for value in values:
                passes = last_passes[value]
                relmse = median([p["relmse"] for p in passes])
                mib = median([p["guide_bytes"] for p in passes]) / 2**20
                spp = median([p["spp"] for p in passes])
                share = median([p["upkeep_share"] for p in passes])
                mark = " (default)" if value == default else ""
                out.append(f"| {label} | {value}{mark} | {spp:.0f} | {fmt(relmse)} | "
                           f"{mib:.1f} | {100 * share:.0f}% |")
                if best is None or relmse < best[1]:
                    best = (value, relmse)
            out.append(f"| {label} | **lowest error: {best[0]}** | | | | |")
        out.append("")

    if args.sweeps:
        out += ["Sweeps run: " + ", ".join(f"`{label}`" for label in args.sweeps.split(",")) +
                "; the others were not run for this report (see docs/defaults.md).", ""]
    if args.sweeps_only:
        (args.out / "sweeps.md").write_text("\n".join(out))
        print(f"report: wrote {args.out / 'sweeps.md'}", file=sys.stderr)
        return
    out += ["## Goals", "",
            f"At {fmt(budgets[-1])} s, medians of the seeds, training included, against the best "
            "`nee` row of the scene.", "",
            "| goal | reached | met |", "| --- | --- | --- |"]
    for name, limit in [("door", 0.5), ("veach-ajar", 0.5), ("window", 0.5)]:
        if name in goals:
            g = goals[name]
            out.append(f"| {name}: relMSE of nee-guided <= {limit} x {g['best_nee']}'s "
                       f"(aim 0.25 x) | {g['ratio']:.2f} x | {'yes' if g['ratio'] <= limit else 'no'} |")
    for name in ("cornell", "cornell-box"):
        if name in goals:
            g = goals[name]
            out.append(f"| {name}: speed-up of nee-guided >= 1.0 x | {g['speedup']:.2f} x | "
                       f"{'yes' if g['speedup'] >= 1.0 else 'no'} |")
    if "veach-bidir" in goals:
        g = goals["veach-bidir"]
        out.append(f"| veach-bidir: relMSE of nee-guided <= {g['best_nee']}'s | "
                   f"{g['ratio']:.2f} x (without the worst 0.1% of pixels {g['trimmed']:.2f} x) | "
                   f"{'yes' if g['ratio'] <= 1.0 else 'no'} |")
    for name, g in goals.items():
        out.append(f"| {name}: every row's image mean within 3 standard errors of the reference "
                   f"| largest \\|z\\| {g['z']:.1f} | {'yes' if g['z'] <= 3.0 else 'no'} |")
    for name in ("door", "veach-ajar"):
        if "vertex_ratio" in goals.get(name, {}):
            ratio = goals[name]["vertex_ratio"]
            out.append(f"| {name}: time per path vertex of nee-guided (classic roulette) <= 1.25 x "
                       f"nee's | {ratio:.2f} x | {'yes' if ratio <= 1.25 else 'no'} |")
    for name, g in goals.items():
        out.append(f"| {name}: guide upkeep (refresh, refinement) <= 25% of thread time | "
                   f"{100 * g['share']:.0f}% | "
                   f"{'yes' if g['share'] <= 0.25 else 'no'} |")
    elapsed = (datetime.datetime.now(datetime.timezone.utc) - started).total_seconds()
    out += ["", "What the sweeps decided: docs/defaults.md. Where the time goes and "
            "what would close the gaps: docs/benchmarks.md.", "",
            f"The run took {elapsed / 60:.1f} minutes.", ""]
    (args.out / "results.md").write_text("\n".join(out))
    print(f"report: wrote {args.out / 'results.md'}", file=sys.stderr)


def vertex_cost(args, all_scenes, goals):
    """Thread time per path vertex of nee-guided with the classic roulette (paths as long as
    nee's) against nee's, one thread, equal spp, in turns; the median of five seeds' ratios,
    each between runs next to each other in time, so that the machine's drift falls on both.
    The exact lookup beside the default one (by cell), for what the lookup costs."""
    spp = {"door": 4} if args.quick else {"door": 32, "veach-ajar": 8}
    out = ["## Cost per path vertex", "",
           "One thread, equal spp, `nee`, `nee-guided --roulette classic` and the same with "
           "`--lookup exact` in turns, five times each (seeds 1-5); times are medians, ratios "
           "the medians of each seed's ratio. The classic roulette keeps the paths as long as "
           "`nee`'s, so the ratio is what guiding adds to a vertex.", "",
           "| scene | spp | nee ns per vertex | nee-guided classic ns per vertex | ratio | "
           "with the exact lookup | ratio |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for scene in all_scenes:
        if scene.name not in spp:
            continue
        ref, _ = reference(args, scene)
        seeds = [1, 2, 3, 4, 5]
        costs = {key: {} for key in ("nee", "guided", "exact")}
        for seed, (key, strategy, extra) in in_turns(seeds, [
                ("nee", "nee", []),
                ("guided", "nee-guided", ["--roulette", "classic"]),
                ("exact", "nee-guided",
                 ["--roulette", "classic", "--lookup", "exact", "--guide-memory", "0"])]):
            command_extra = ["--threads", 1, "--spp", spp[scene.name], *extra]
            rows, _ = render_spp(args, scene, ref, f"cost-{key}", strategy, seed, command_extra)
            costs[key][seed] = rows[-1]["vertex_nanoseconds"]
        nee, guided, exact = (median(costs[k].values()) for k in ("nee", "guided", "exact"))
        ratio, exact_ratio = (median([costs[k][s] / costs["nee"][s] for s in seeds])
                              for k in ("guided", "exact"))
        goals.setdefault(scene.name, {})["vertex_ratio"] = ratio
        out.append(f"| {scene.name} | {spp[scene.name]} | {nee:.0f} | {guided:.0f} | "
                   f"{ratio:.2f} x | {exact:.0f} | {exact_ratio:.2f} x |")
    return out + [""]


def film_sizes(args, all_scenes, seconds):
    """nee and nee-guided at the scene's film and at production films, for the same time: the
    relMSE of seed 2's image against seed 1's, an independent image of the same strategy, so
    that no reference is needed at any size (its expectation is twice the image's relMSE, for
    both strategies alike)."""
    sizes = [(32, 24), (64, 48)] if args.quick else [None, (1280, 720), (1920, 1080)]
    names = ("door",) if args.quick else ("door", "veach-ajar")
    out = ["## Film sizes", "",
           f"`nee` and `nee-guided` for {fmt(seconds)} s each (training counted), two threads; "
           "relMSE of the seed-2 image against the seed-1 image of the same strategy (twice "
           "its relMSE against the truth, in expectation), so the speed-up is the ratio of the "
           "two; ns per vertex: thread time per path vertex; the guide's memory at the end.",
           "",
           "| scene | film | nee spp | nee relMSE | nee ns per vertex | nee-guided spp | "
           "nee-guided relMSE | ns per vertex | ratio | speed-up | guide MiB |",
           "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    threads = ["--threads", args.threads] if args.threads else []
    for scene in all_scenes:
        if scene.name not in names:
            continue
        folder = args.work / scene.name
        folder.mkdir(parents=True, exist_ok=True)
        for size in sizes:
            w, h = size or (scene.width, scene.height)
            rows = {}
            for strategy in ("nee", "nee-guided"):
                first = folder / f"film-{w}x{h}-{strategy}-1"
                second = folder / f"film-{w}x{h}-{strategy}-2"
                common = [args.render, "--scene", scene.scene, "--strategy", strategy,
                          "--width", w, "--height", h, "--time", seconds, *threads]
                run([*common, "--seed", 1, "--out", first], with_suffix(first, ".log"))
                run([*common, "--seed", 2, "--out", second, "--reference",
                     with_suffix(first, ".exr"), "--csv", with_suffix(second, ".csv")],
                    with_suffix(second, ".log"))
                rows[strategy] = read_csv(with_suffix(second, ".csv"))[-1]
            nee, guided = rows["nee"], rows["nee-guided"]
            speed_up = (nee["relmse"] * nee["seconds"]) / (guided["relmse"] * guided["seconds"])
            out.append(f"| {scene.name} | {w} x {h} | {nee['spp']:.0f} | {fmt(nee['relmse'])} | "
                       f"{nee['vertex_nanoseconds']:.0f} | {guided['spp']:.0f} | "
                       f"{fmt(guided['relmse'])} | {guided['vertex_nanoseconds']:.0f} | "
                       f"{guided['vertex_nanoseconds'] / nee['vertex_nanoseconds']:.2f} x | "
                       f"{speed_up:.2f} x | {guided['guide_bytes'] / 2**20:.1f} |")
    return out + [""]


def git_commit():
    try:
        return subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


if __name__ == "__main__":
    main()
