#!/usr/bin/env python3
"""Two builds compared on a shared, noisy machine: runs alternate between them (A B, then B A),
so that the machine's drift falls on both, and each figure is a median over the runs.

  scripts/ab.py bench A/rlpg-bench B/rlpg-bench --filter REGEX [--runs 11]
      each benchmark's real time in A and B, and B / A
  scripts/ab.py render A/rlpg-render B/rlpg-render --scene door [--spp 32] [--seeds 12]
      [-- extra rlpg-render options, e.g. --width 320 --height 180]
      one thread, equal spp: ns per path vertex of nee and of nee-guided --roulette classic
      in A and B, four runs next to each other per seed; B / A of each, and each build's
      guided / nee (the ratio of docs/results.md, "Cost per path vertex")
  scripts/ab.py error A/rlpg-render B/rlpg-render --scene door --reference REF.exr
      [--seconds 20 | --spp N] [--seeds 3] [-- extra rlpg-render options]
      two threads, equal time (or equal spp): relMSE of nee-guided in A and B against the
      reference, the builds in turns per seed; each build's median, mean and B / A
"""
import argparse
import csv
import json
import statistics
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path


def in_turns(items, run):
    """items in order on even runs, reversed on odd ones."""
    return items if run % 2 == 0 else items[::-1]


def bench(args):
    times = defaultdict(lambda: defaultdict(list))
    for run in range(args.runs):
        for build, binary in in_turns([("A", args.a), ("B", args.b)], run):
            out = subprocess.run([binary, f"--benchmark_filter={args.filter}",
                                  "--benchmark_min_time=0.1", "--benchmark_format=json"],
                                 capture_output=True, text=True, check=True).stdout
            for b in json.loads(out)["benchmarks"]:
                times[b["name"]][build].append(b["real_time"])
    for name, t in times.items():
        a, b = statistics.median(t["A"]), statistics.median(t["B"])
        print(f"{name:64s} A {a:8.1f}  B {b:8.1f}  B/A {b / a:.3f}")


def render(args):
    strategies = {"nee": ["--strategy", "nee"],
                  "guided": ["--strategy", "nee-guided", "--roulette", "classic"]}
    with tempfile.TemporaryDirectory() as work:
        table = Path(work) / "passes.csv"

        def vertex_ns(binary, strategy, seed):
            subprocess.run([binary, "--scene", args.scene, *strategies[strategy], "--spp",
                            str(args.spp), "--threads", "1", "--seed", str(seed), "--out",
                            str(Path(work) / "image"), "--csv", str(table), *args.extra],
                           capture_output=True, check=True)
            with open(table) as f:
                return float(list(csv.DictReader(f))[-1]["vertex_nanoseconds"])

        rows = []
        for seed in range(1, args.seeds + 1):
            runs = [("A", "nee"), ("A", "guided"), ("B", "guided"), ("B", "nee")]
            row = {(build, s): vertex_ns(args.a if build == "A" else args.b, s, seed)
                   for build, s in in_turns(runs, seed)}
            rows.append(row)
            print(seed, " ".join(f"{b}-{s} {v:.0f}" for (b, s), v in sorted(row.items())),
                  flush=True)

    def median_of(f):
        return statistics.median(f(r) for r in rows)
    print(f"guided B/A {median_of(lambda r: r['B', 'guided'] / r['A', 'guided']):.3f}, "
          f"nee B/A {median_of(lambda r: r['B', 'nee'] / r['A', 'nee']):.3f}, "
          f"guided / nee: A {median_of(lambda r: r['A', 'guided'] / r['A', 'nee']):.3f}, "
          f"B {median_of(lambda r: r['B', 'guided'] / r['B', 'nee']):.3f}")


def error(args):
    with tempfile.TemporaryDirectory() as work:
        table = Path(work) / "passes.csv"

        def relmse(binary, seed):
            budget = ["--spp", str(args.spp)] if args.spp else ["--time", str(args.seconds)]
            subprocess.run([binary, "--scene", args.scene, "--strategy", "nee-guided", *budget,
                            "--seed", str(seed), "--reference",
                            args.reference, "--out", str(Path(work) / "image"), "--csv",
                            str(table), *args.extra], capture_output=True, check=True)
            with open(table) as f:
                return float(list(csv.DictReader(f))[-1]["relmse"])

        errors = defaultdict(list)
        for seed in range(1, args.seeds + 1):
            for build, binary in in_turns([("A", args.a), ("B", args.b)], seed):
                errors[build].append(relmse(binary, seed))
            print(seed, f"A {errors['A'][-1]:.5g} B {errors['B'][-1]:.5g}", flush=True)
    for name, f in (("median", statistics.median), ("mean", statistics.mean)):
        a, b = f(errors["A"]), f(errors["B"])
        print(f"relMSE {name} A {a:.5g} B {b:.5g} B/A {b / a:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    modes = parser.add_subparsers(dest="mode", required=True)
    b = modes.add_parser("bench")
    b.add_argument("a")
    b.add_argument("b")
    b.add_argument("--filter", required=True)
    b.add_argument("--runs", type=int, default=11)
    r = modes.add_parser("render")
    r.add_argument("a")
    r.add_argument("b")
    r.add_argument("--scene", default="door")
    r.add_argument("--spp", type=int, default=32)
    r.add_argument("--seeds", type=int, default=12)
    e = modes.add_parser("error")
    e.add_argument("a")
    e.add_argument("b")
    e.add_argument("--scene", default="door")
    e.add_argument("--reference", required=True)
    e.add_argument("--seconds", type=float, default=20.0)
    e.add_argument("--spp", type=int, default=0, help="equal spp instead of equal time")
    e.add_argument("--seeds", type=int, default=3)
    argv = sys.argv[1:]
    cut = argv.index("--") if "--" in argv else len(argv)
    args = parser.parse_args(argv[:cut])
    args.extra = argv[cut + 1:]  # more rlpg-render options
    {"bench": bench, "render": render, "error": error}[args.mode](args)


if __name__ == "__main__":
    main()
