#!/usr/bin/python3
"""Time against error: one point per benchmark row, one colour per variant (phongcl modes,
the plain C++ baselines and the Halide peer), log scales. Reads the Google Benchmark JSON
of phongcl_bench, the ratios.json of phongcl_ratios and/or the JSON of `phongcl bench
--json` (every mode; `phongcl bench --plot` runs this script with it).

    bench/plot.py --out time_vs_error.png [--sweep sweep.json] [--ratios ratios.json]
                  [--bench bench.json]
"""
import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ZERO_ERROR = 1e-9  # where rows with no error (reference itself) are drawn, marked "x"
VARIANTS = ["reference", "precise", "fast", "baseline_scalar", "baseline_openmp_simd",
            "halide_pow", "halide_fast_pow"]
# Each mode's bound on the max relative error (docs/model.md), drawn as a line.
BOUNDS = {"precise": 1e-5, "fast": 1e-3}


def sweep_points(path):
    """(variant, seconds, error, label) per row of a Google Benchmark JSON file."""
    with open(path) as file:
        data = json.load(file)
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    for row in data["benchmarks"]:
        if row.get("error_occurred") or "max_rel_error" not in row:
            continue
        variant, size, lights, shininess = row["name"].split("/")[:4]
        yield (variant, row["real_time"] * scale[row["time_unit"]], row["max_rel_error"],
               f"{size} {lights} {shininess}")


def ratio_points(path):
    """(variant, whole-shade median seconds, error, label) per row of phongcl_ratios' JSON."""
    with open(path) as file:
        data = json.load(file)
    for row in data["rows"]:
        yield (row["variant"], row["seconds_shade_median"], row["max_rel_error"],
               f"{row['width']}x{row['height']} lights:{row['lights']} "
               f"shininess:{row['shininess']}")


def bench_points(path):
    """(mode, whole-shade median seconds, error, label) per row of `phongcl bench --json`;
    a tolerance row is its own variant ("fast, tolerance 0.001")."""
    with open(path) as file:
        data = json.load(file)
    for row in data["rows"]:
        yield (row["name"], row["seconds_shade_median"], row["max_rel_error"],
               f"{data['width']}x{data['height']} lights:{data['lights']}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", help="Google Benchmark JSON from phongcl_bench")
    parser.add_argument("--ratios", help="ratios.json from phongcl_ratios")
    parser.add_argument("--bench", help="JSON of phongcl bench (every mode)")
    parser.add_argument("--out", required=True, help="PNG to write")
    args = parser.parse_args()
    if not args.sweep and not args.ratios and not args.bench:
        parser.error("give --sweep, --ratios and/or --bench")

    figure, axes = plt.subplots(figsize=(9, 6))
    sources = [(args.sweep, sweep_points, "o", "sweep"), (args.ratios, ratio_points, "s", "table"),
               (args.bench, bench_points, "D", "phongcl bench")]
    for path, read, marker, source in sources:
        if not path:
            continue
        points = list(read(path))
        variants = VARIANTS + sorted({p[0] for p in points} - set(VARIANTS))
        # A colour per variant present (ten before they repeat): counting absent variants too
        # gave Halide's schedules the colours of phongcl's modes.
        present = [v for v in variants if any(p[0] == v for p in points)]
        for index, variant in enumerate(present):
            rows = [p for p in points if p[0] == variant]
            colour = f"C{index % 10}"
            exact = [p for p in rows if p[2] <= 0]
            inexact = [p for p in rows if p[2] > 0]
            if inexact:
                axes.scatter([p[1] for p in inexact], [p[2] for p in inexact], color=colour,
                             marker=marker, s=28, label=f"{variant} ({source})")
            if exact:
                axes.scatter([p[1] for p in exact], [ZERO_ERROR] * len(exact), color=colour,
                             marker="x", s=28,
                             label=f"{variant} ({source}, error 0 drawn at {ZERO_ERROR:g})")
    axes.set_xscale("log")
    axes.set_yscale("log")
    for (mode, bound), style in zip(BOUNDS.items(), ["--", ":"]):
        axes.axhline(bound, color="grey", linestyle=style, linewidth=0.8)
        axes.text(axes.get_xlim()[0], bound, f" {mode} bound {bound:g}", va="bottom", fontsize=8)
    axes.set_xlabel("seconds per call: whole shade (table, phongcl bench; median); "
                    "phongcl's kernel in the sweep" if args.sweep else
                    "whole shade per call (s), median")
    axes.set_ylabel("max relative error against reference")
    title = "phongcl modes, plain C++ baselines and Halide: time against error"
    if args.bench and not args.sweep and not args.ratios:
        with open(args.bench) as file:
            data = json.load(file)
        title = (f"phongcl bench: {data['input']}, {data['lights']} lights, {data['device']}\n"
                 f"whole-shade median of {data['rounds']} rounds against max relative error")
    axes.set_title(title, fontsize=10)
    axes.legend(fontsize=7, loc="best")
    figure.tight_layout()
    figure.savefig(args.out, dpi=120)


if __name__ == "__main__":
    main()
