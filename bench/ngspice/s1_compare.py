#!/usr/bin/env python3
"""Figures of bench/ngspice_vs_exact.sh and the checks of its ctest (bench/ngspice/check_s1_netlist.sh).

  report  --ngspice RESULTS --ngspice-s S --bd METRICS --bd-s S,S,... --ref METRICS --engine FLAGS
          prints times, ratio, ngspice's time points, and per run the first segment's switch count,
          fs and mean vo against the reference.
  check   --ngspice RESULTS --bd METRICS --tol N: first segment's switch counts, whole and in the
          steady-state window, within N of each other (exit 1 otherwise).
  pwl     --netlist S1.cir --csv S1.csv: the netlist's Vin and Iload PWL sources equal the vin and
          iload columns boostdesign simulate wrote for S1 (exit 1 otherwise).
"""
import argparse
import csv
import json
import re
import statistics
import sys


def ngspice_results(path):
    """name = value lines that ngspice's print writes."""
    out = {}
    with open(path) as f:
        for ln in f:
            m = re.match(r"^\s*(\w+)\s*=\s*(\S+)", ln)
            if m:
                out[m.group(1)] = float(m.group(2))
    return out


def first_segment(metrics_path):
    with open(metrics_path) as f:
        m = json.load(f)
    if m["status"] != "completed":
        sys.exit("%s: status %s (%s)" % (metrics_path, m["status"], m["message"]))
    return m, m["segments"][0]


def rel(a, b):
    """(a - b) / b, 0 when they agree to rounding (fs from ngspice is a count over a window)."""
    if not b:
        return float("nan")
    r = (a - b) / b
    return 0.0 if abs(r) < 1e-14 else r


def report(a):
    ng = ngspice_results(a.ngspice)
    bd_m, bd = first_segment(a.bd)
    ref_m, ref = first_segment(a.ref)
    bd_times = sorted(float(x) for x in a.bd_s.split(","))
    bd_med = statistics.median(bd_times)
    # The netlist's windows are the segment's last 20 %, as SimOptions::steady_fraction.
    tw = ref["t_window_start"]
    print("S1 of %s, %g s, noise-free; reference: boostdesign event-located at Ts = %g s (controller period %g s)"
          % (a.config, ref_m["t_end"], ref_m["Ts"], ref_m["controller_period"]))
    print("")
    print("whole process wall time")
    print("  ngspice -b (default adaptive stepping, %s tolerances, %d time points): %.2f s (CPU %.2f s)"
          % (a.tolerances, ng["npts"], a.ngspice_s, a.ngspice_cpu_s))
    bd_cpu = statistics.median(float(x) for x in a.bd_cpu_s.split(","))
    synth = sorted(float(x) for x in a.synth_s.split(","))
    print("  boostdesign simulate %s: median %.4f s of %d (%s), CPU median %.4f s"
          % (a.engine, bd_med, len(bd_times), ", ".join("%.4f" % t for t in bd_times), bd_cpu))
    print("    synth --no-validate alone, the design simulate makes first (median of %d): %.4f s"
          % (len(synth), statistics.median(synth)))
    print("  ratio ngspice / boostdesign: %.0f x" % (a.ngspice_s / bd_med))
    print("  (reference run: %.2f s)" % a.ref_s)
    print("")
    print("first segment [%g, %g] s (vin %g V, iLoad %g A), steady-state window from %g s"
          % (ref["t_start"], ref["t_end"], ref["vin_mean"], ref["iload_mean"], tw))
    print("  %-22s %12s %9s %14s %11s %14s %11s" % ("run", "switches", "diff", "fs (Hz)", "fs rel", "vo mean (V)", "vo rel"))
    rows = [("reference (Ts 5 ns)", ref["switch_count"], ref["fs_avg"], ref["vo_mean"]),
            ("boostdesign", bd["switch_count"], bd["fs_avg"], bd["vo_mean"]),
            ("ngspice", ng["sw0"], ng["fs0"], ng["vo0"])]
    for name, sw, fs, vo in rows:
        print("  %-22s %12d %+9d %14.6g %+11.2e %14.9g %+11.2e"
              % (name, round(sw), round(sw) - ref["switch_count"], fs, rel(fs, ref["fs_avg"]), vo, rel(vo, ref["vo_mean"])))
    print("")
    print("switch count per segment (reference / boostdesign / ngspice)")
    for k, s in enumerate(ref_m["segments"]):
        b = bd_m["segments"][k]
        print("  [%5.3f, %5.3f] s  %7d %7d %7d" % (s["t_start"], s["t_end"], s["switch_count"], b["switch_count"],
                                                 round(ng.get("sw%d" % k, float("nan")))))


def check(a):
    ng = ngspice_results(a.ngspice)
    _, bd = first_segment(a.bd)
    ok = True
    for what, n_ng, n_bd in (("segment", ng["sw0"], bd["switch_count"]), ("window", ng["wsw0"], None)):
        if n_bd is None:
            n_bd = round(bd["fs_avg"] * 2 * (bd["t_end"] - bd["t_window_start"]))
        d = round(n_ng) - n_bd
        print("first segment, %s: ngspice %d switches, boostdesign %d, difference %+d (tolerance %d)"
              % (what, round(n_ng), n_bd, d, a.tol))
        ok = ok and abs(d) <= a.tol
    sys.exit(0 if ok else 1)


def pwl_points(netlist, source):
    with open(netlist) as f:
        for ln in f:
            if ln.startswith(source + " "):
                m = re.search(r"PWL\(([^)]*)\)", ln)
                if not m:
                    sys.exit("%s: %s is not a PWL source" % (netlist, source))
                v = [float(x) for x in m.group(1).split()]
                return list(zip(v[0::2], v[1::2]))
    sys.exit("%s: no %s line" % (netlist, source))


def pwl_value(pts, t):
    if t >= pts[-1][0]:
        return pts[-1][1]
    for (t0, v0), (t1, v1) in zip(pts, pts[1:]):
        if t0 <= t < t1:
            return v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    return pts[0][1]


def pwl(a):
    vin, iload = pwl_points(a.netlist, "Vin"), pwl_points(a.netlist, "Iload")
    bad = n = 0
    with open(a.csv) as f:
        for row in csv.DictReader(f):
            t = float(row["t"])
            for pts, col in ((vin, "vin"), (iload, "iload")):
                want = float(row[col])
                got = pwl_value(pts, t)
                n += 1
                if abs(got - want) > 1e-6 * max(1.0, abs(want)):
                    bad += 1
                    if bad <= 5:
                        print("t = %.9g s: netlist %s = %.12g, boostdesign %.12g" % (t, col, got, want))
    print("PWL sources against boostdesign's S1 CSV: %d of %d values differ" % (bad, n))
    sys.exit(1 if bad or n == 0 else 0)


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("report")
    r.add_argument("--config", required=True)
    r.add_argument("--ngspice", required=True)
    r.add_argument("--ngspice-s", type=float, required=True)
    r.add_argument("--ngspice-cpu-s", type=float, required=True)
    r.add_argument("--ref-s", type=float, required=True)
    r.add_argument("--bd", required=True)
    r.add_argument("--bd-s", required=True)
    r.add_argument("--bd-cpu-s", required=True)
    r.add_argument("--synth-s", required=True)
    r.add_argument("--ref", required=True)
    r.add_argument("--engine", required=True)
    r.add_argument("--tolerances", default="export")
    c = sub.add_parser("check")
    c.add_argument("--ngspice", required=True)
    c.add_argument("--bd", required=True)
    c.add_argument("--tol", type=int, default=2)
    p = sub.add_parser("pwl")
    p.add_argument("--netlist", required=True)
    p.add_argument("--csv", required=True)
    a = ap.parse_args()
    {"report": report, "check": check, "pwl": pwl}[a.cmd](a)


if __name__ == "__main__":
    main()
