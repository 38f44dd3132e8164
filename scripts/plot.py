#!/usr/bin/python3
"""Plot a boostdesign simulation CSV (docs/simulator.md) as the paper's figure set.

Usage: python3 scripts/plot.py DIR/<scenario>.csv [-o OUT.png]

Writes one PNG (default: the CSV path with .png) with, stacked over time:
  vo and iL (every scenario); vin with p1_hat and iLoad with p2_hat (when the estimate
  differs from the nominal, i.e. S2, S3 and custom runs with the estimator); and for S3
  (irradiance column present) the irradiance, the battery current and the battery voltage.
Uses matplotlib's Agg backend; the PNG carries no timestamp.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise SystemExit(f"plot.py: {path}: no data rows")
    header = rows[0]
    cols = {name: [] for name in header}
    for r in rows[1:]:
        for name, v in zip(header, r):
            cols[name].append(float(v))
    for needed in ("t", "iL", "vo", "vin", "iload", "p1_hat", "p2_hat"):
        if needed not in cols:
            raise SystemExit(f"plot.py: {path}: missing column {needed}")
    return cols


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output")
    args = ap.parse_args(argv)
    c = read_columns(args.csv)
    out = args.output or os.path.splitext(args.csv)[0] + ".png"
    name = os.path.splitext(os.path.basename(args.csv))[0]
    t = c["t"]
    estimated = any(abs(a - b) > 1e-9 for a, b in zip(c["p1_hat"], c["p1_hat"][:1] * len(t))) or any(
        abs(a - b) > 1e-9 for a, b in zip(c["p2_hat"], c["p2_hat"][:1] * len(t)))
    s3 = "irradiance" in c
    panels = [("vo", "output voltage $v_o$ (V)", [("vo", "$v_o$")]),
              ("iL", "inductor current $i_L$ (A)", [("iL", "$i_L$")])]
    if estimated or s3:
        panels.append(("vin", "input voltage (V)", [("vin", "$v_{in}$"), ("p1_hat", r"$\hat p_1$")]))
        panels.append(("iload", "load current (A)", [("iload", "$i_{Load}$"), ("p2_hat", r"$\hat p_2$")]))
    if s3:
        panels.append(("irr", "irradiance (W/m²)", [("irradiance", "$G$")]))
        panels.append(("ibat", "battery charging current (A)", [("i_bat", "$i_{bat}$")]))
        panels.append(("vbat", "battery voltage (V)", [("v_bat", "$v_{bat}$")]))
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels)), sharex=True, squeeze=False)
    for ax, (_, ylabel, series) in zip(axes[:, 0], panels):
        for col, label in series:
            ax.plot(t, c[col], label=label, linewidth=0.8)
        ax.set_ylabel(ylabel)
        ax.grid(True, linewidth=0.3)
        if len(series) > 1:
            ax.legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"boostdesign simulation: {name}")
    fig.tight_layout(rect=(0, 0, 1, 0.98))  # leave room for the title
    fig.savefig(out, dpi=120, metadata={"Software": None})
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
