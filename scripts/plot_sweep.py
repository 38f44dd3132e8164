#!/usr/bin/python3
"""Plot a boostdesign sweep: a pass/fail map and a metric over the first two grid axes.

Usage: scripts/plot_sweep.py SWEEP_DIR [-o OUT.png] [--metric alpha_max] [--x KEY --y KEY]

Reads SWEEP_DIR/results.csv (docs/sweeps.md, "results.csv"). The grid axes are the columns
between "point" and "sample" (or "status" when the sweep has no Monte Carlo axis). With
Monte Carlo samples, each grid cell shows the pass fraction and the worst metric over its
samples (lowest alpha_max / min_eig_P, highest max_eig_lmi / h_nominal). A sweep without a
grid is drawn over its first two Monte Carlo parameters instead, one dot per point.
--x/--y choose other swept columns (grid axes, or Monte Carlo parameters) as the axes.
Uses Debian's python3-matplotlib (the Agg backend: no display needed).
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

# Metric -> (label with unit, True when the lowest value is the worst).
METRICS = {
    "alpha_max": ("largest feasible decay rate \u0101 (1/s)", True),
    "min_eig_P": ("certificate margin \u03bb_min(P)", True),
    "max_eig_lmi": ("certificate margin max \u03bb_max(LMI)", False),
    "h_nominal": ("hysteresis width h at nominal p", False),
}


def read_results(directory):
    path = os.path.join(directory, "results.csv")
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [dict(zip(header, r)) for r in reader]
    if "status" not in header:
        sys.exit(f"{path}: not a sweep results.csv (no status column)")
    end = header.index("sample") if "sample" in header else header.index("status")
    grid = header[1:end]
    mc = header[end + 1:header.index("status")] if "sample" in header else []
    return header, rows, grid, mc


def number(text):
    return float(text) if text not in ("", None) else None


def ordered_values(rows, key):
    """Distinct values of a column in first-appearance order (the sweep file's order)."""
    seen = []
    for r in rows:
        if r[key] not in seen:
            seen.append(r[key])
    return seen


def plot_grid(ax_pass, ax_metric, rows, grid, metric):
    x_key = grid[0]
    y_key = grid[1] if len(grid) > 1 else None
    xs = ordered_values(rows, x_key)
    ys = ordered_values(rows, y_key) if y_key else [""]
    lowest_worst = METRICS[metric][1]
    passed = [[0] * len(xs) for _ in ys]
    total = [[0] * len(xs) for _ in ys]
    worst = [[None] * len(xs) for _ in ys]
    for r in rows:
        i = ys.index(r[y_key]) if y_key else 0
        j = xs.index(r[x_key])
        total[i][j] += 1
        passed[i][j] += r["pass"] == "true"
        v = number(r.get(metric, ""))
        if v is not None:
            w = worst[i][j]
            worst[i][j] = v if w is None else (min(w, v) if lowest_worst else max(w, v))
    fraction = [[passed[i][j] / total[i][j] if total[i][j] else float("nan")
                 for j in range(len(xs))] for i in range(len(ys))]
    image = ax_pass.imshow(fraction, origin="lower", cmap=ListedColormap(plt.cm.RdYlGn(range(256))),
                           vmin=0, vmax=1, aspect="auto")
    for i in range(len(ys)):
        for j in range(len(xs)):
            ax_pass.text(j, i, f"{passed[i][j]}/{total[i][j]}", ha="center", va="center", fontsize=8)
    plt.colorbar(image, ax=ax_pass, label="pass fraction")
    ax_pass.set_title("pass / fail")
    values = [[float("nan") if v is None else v for v in row] for row in worst]
    image = ax_metric.imshow(values, origin="lower", cmap="viridis", aspect="auto")
    plt.colorbar(image, ax=ax_metric, label=METRICS[metric][0])
    ax_metric.set_title(("worst " if any(t > 1 for row in total for t in row) else "") + metric)
    for ax in (ax_pass, ax_metric):
        ax.set_xticks(range(len(xs)), xs, rotation=30, ha="right")
        ax.set_xlabel(x_key)
        ax.set_yticks(range(len(ys)), ys)
        ax.set_ylabel(y_key or "")


def plot_samples(ax_pass, ax_metric, rows, mc, metric):
    x_key = mc[0]
    y_key = mc[1] if len(mc) > 1 else metric
    x = [number(r[x_key]) for r in rows]
    y = [number(r[y_key]) for r in rows]
    ok = [r["pass"] == "true" for r in rows]
    for flag, color, label in ((True, "tab:green", "pass"), (False, "tab:red", "fail")):
        pts = [(a, b) for a, b, o in zip(x, y, ok) if o == flag and a is not None and b is not None]
        if pts:
            ax_pass.scatter([p[0] for p in pts], [p[1] for p in pts], s=6, c=color,
                            label=f"{label} ({len(pts)})")
    ax_pass.legend()
    ax_pass.set_title("pass / fail")
    m = [number(r.get(metric, "")) for r in rows]
    pts = [(a, b, c) for a, b, c in zip(x, y, m) if None not in (a, b, c)]
    image = ax_metric.scatter([p[0] for p in pts], [p[1] for p in pts], c=[p[2] for p in pts], s=6,
                              cmap="viridis")
    plt.colorbar(image, ax=ax_metric, label=METRICS[metric][0])
    ax_metric.set_title(metric)
    for ax in (ax_pass, ax_metric):
        ax.set_xlabel(x_key + " (SI)")
        ax.set_ylabel(y_key + ("" if y_key == metric else " (SI)"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir")
    parser.add_argument("-o", "--output", help="PNG path (default SWEEP_DIR/sweep.png)")
    parser.add_argument("--metric", default="alpha_max", choices=sorted(METRICS))
    parser.add_argument("--x", help="swept column for the horizontal axis")
    parser.add_argument("--y", help="swept column for the vertical axis")
    args = parser.parse_args()
    _, rows, grid, mc = read_results(args.sweep_dir)
    for chosen in (args.y, args.x):  # x ends up first
        if chosen is None:
            continue
        if chosen in grid:
            grid = [chosen] + [k for k in grid if k != chosen]
        elif chosen in mc:
            mc = [chosen] + [k for k in mc if k != chosen]
        else:
            sys.exit(f"--x/--y: {chosen} is not a swept column ({', '.join(grid + mc)})")
    if not rows:
        sys.exit("no points to plot")
    if not grid and not mc:
        sys.exit("the sweep has neither grid axes nor Monte Carlo parameters to plot over")
    fig, (ax_pass, ax_metric) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    if grid:
        plot_grid(ax_pass, ax_metric, rows, grid, args.metric)
    else:
        plot_samples(ax_pass, ax_metric, rows, mc, args.metric)
    failed = sum(r["pass"] != "true" for r in rows)
    fig.suptitle(f"{os.path.basename(os.path.normpath(args.sweep_dir))}: "
                 f"{len(rows)} points, {failed} failing")
    out = args.output or os.path.join(args.sweep_dir, "sweep.png")
    fig.savefig(out, dpi=110, metadata={"Software": None})
    print(out)


if __name__ == "__main__":
    main()
