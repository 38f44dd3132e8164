#!/usr/bin/env python3
"""The paper's scenario S1 as an ngspice netlist, from the netlist `boostdesign export spice` writes.

The export (docs/spice.md) holds the converter and its switching controller at one operating
point with p known. In S1 the estimator is off and the controller assumes the nominal p
(SwitchingController form None, p_known = nominal_parameters), so x* and h are the export's at the
nominal point; only the plant's vin and iLoad step. This script replaces the export's DC sources
Vin and Iload by the S1 steps (src/scenario.cpp paper_steps) as PWL sources and its .control block
by a run over the S1 horizon that counts the switching transitions of sigma and measures the mean
vo and iL per segment, the quantities of boostdesign's metrics.json (src/sim_metrics.cpp).

Usage: s1_netlist.py CONFIG.json EXPORTED.cir OUT.cir [--t-end S] [--tstep S] [--tmax S] [--tolerances export|ngspice]
"""
import argparse
import json
import re
import sys

S1_T_END_S = 0.4
# Rise time of a PWL step, ending at the event: ngspice needs strictly increasing PWL times, and
# the simulator applies the new value from the event on. 1 ns is 2e-4 of the paper's target
# switching period (5 us).
STEP_RISE_S = 1e-9
STEADY_FRACTION = 0.2  # SimOptions::steady_fraction: the window is the segment's last 20 %


def fail(msg):
    sys.exit("s1_netlist.py: " + msg)


def s1_profiles(circuit):
    """vin and iLoad of S1 as (t, value) steps, as src/scenario.cpp paper_steps builds them."""
    try:
        v, i = circuit["vin"], circuit["iload"]
        vin = [(0.0, v["nominal"]), (0.1, v["min"]), (0.2, v["max"]), (0.3, v["nominal"])]
        iload = [(0.0, i["min"]), (0.15, i["max"]), (0.25, 0.5 * (i["min"] + i["max"])), (0.3, i["min"])]
    except (KeyError, TypeError) as e:
        fail("circuit.vin and circuit.iload need nominal, min and max (missing %s)" % e)
    return vin, iload


def pwl(steps, t_end):
    pts = ["0 " + fmt(steps[0][1])]
    for (t, val), (_, prev) in zip(steps[1:], steps[:-1]):
        if t >= t_end:
            break
        pts.append(" ".join(fmt(x) for x in (t - STEP_RISE_S, prev, t, val)))
    return "PWL(" + " ".join(pts) + ")"


def fmt(x):
    return repr(float(x))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("exported")
    ap.add_argument("out")
    ap.add_argument("--t-end", type=float, default=S1_T_END_S, help="horizon (s), default the whole S1, 0.4")
    ap.add_argument("--tstep", type=float, default=1e-6,
                    help="tran TSTEP (s); without --tmax ngspice's maximum step is min(TSTEP, t_end/50)")
    ap.add_argument("--tmax", type=float, default=0.0, help="tran TMAX (s), 0: not given (ngspice's default)")
    ap.add_argument("--tolerances", choices=["export", "ngspice"], default="export",
                    help="export: the export's .options (reltol=1e-6 ...); ngspice: ngspice's defaults")
    ap.add_argument("--results", default="s1_results.txt", help="file ngspice writes its figures into")
    a = ap.parse_args()

    with open(a.config) as f:
        circuit = json.load(f)["circuit"]
    vin, iload = s1_profiles(circuit)
    with open(a.exported) as f:
        text = f.read()

    # The export must be at the nominal point from power-up: that is what the S1 controller assumes
    # and where S1 starts (iL = 0, vo = vin(0)).
    m = re.search(r"^\* Operating point p = \[vin, iLoad\] = \[(\S+) V, (\S+) A\]", text, re.M)
    if not m or float(m.group(1)) != vin[0][1] or float(m.group(2)) != circuit["iload"]["nominal"]:
        fail("%s is not exported at the nominal point (run 'boostdesign export spice' without --vin/--iload)" % a.exported)
    if "* Initial state: power-up" not in text:
        fail("%s does not start at power-up (export it without --from-equilibrium)" % a.exported)

    lines = text.splitlines()
    out, in_control, n_vin, n_iload = [], False, 0, 0
    for ln in lines:
        if ln.startswith(".control"):
            in_control = True
            continue
        if in_control:
            if ln.startswith(".endc"):
                in_control = False
            continue
        if ln == ".end":
            continue
        if ln.startswith(".options") and a.tolerances == "ngspice":
            ln = ".options itl4=100"
        if re.match(r"^Vin in 0 DC ", ln):
            ln, n_vin = "Vin in 0 " + pwl(vin, a.t_end), n_vin + 1
        elif re.match(r"^Iload out 0 DC ", ln):
            ln, n_iload = "Iload out 0 " + pwl(iload, a.t_end), n_iload + 1
        out.append(ln)
    if n_vin != 1 or n_iload != 1:
        fail("%s: expected one 'Vin in 0 DC' and one 'Iload out 0 DC' line (found %d, %d): the export changed"
             % (a.exported, n_vin, n_iload))

    bounds = sorted({t for t, _ in vin + iload if 0.0 < t < a.t_end} | {0.0, a.t_end})
    head = [
        "* Scenario S1 (src/scenario.cpp paper_steps, estimator off, p_hat = nominal p) over %s s, written by" % fmt(a.t_end),
        "* bench/ngspice/s1_netlist.py from the export's netlist (its header follows): Vin and Iload are the S1 steps",
        "* (PWL, %s s rise ending at each event)," % fmt(STEP_RISE_S),
        "* the .control block counts sigma's transitions and measures vo and iL per segment into %s." % a.results,
        "* Tolerances: %s." % ("the export's" if a.tolerances == "export" else "ngspice's defaults (reltol 1e-3 ...)"),
        "* The export's header below describes its own .tran and measurements, which this replaces.",
        "",
    ]
    tran = "tran %s %s%s uic" % (fmt(a.tstep), fmt(a.t_end), (" 0 " + fmt(a.tmax)) if a.tmax > 0 else "")
    ctl = [".control", "set numdgt=15", tran,
           "let npts = length(time)",
           "* transitions of sigma between consecutive time points, at the later point's time",
           "let sg = v(sig) gt 0.5",
           "let np = length(sg)",
           "let tt = time[1,np-1]",
           "let ch = abs(sg[1,np-1] - sg[0,np-2])",
           "let nch = length(ch)",
           "* window means by the trapezoidal rule at full precision (meas prints 7 digits)",
           "* the weight of a step is its part inside the window (tp: the step's start)",
           "let tp = time[0,np-2]",
           "let vo_all = v(out)",
           "let il_all = i(VIL)",
           "let vom = (vo_all[1,np-1] + vo_all[0,np-2]) / 2",
           "let ilm = (il_all[1,np-1] + il_all[0,np-2]) / 2"]
    names = ["npts"]
    for k in range(len(bounds) - 1):
        t0, t1 = bounds[k], bounds[k + 1]
        tw = t1 - STEADY_FRACTION * (t1 - t0)
        ctl += ["let sw%d = mean(ch * (tt gt %s) * (tt le %s)) * nch" % (k, fmt(t0), fmt(t1)),
                "let wsw%d = mean(ch * (tt gt %s) * (tt le %s)) * nch" % (k, fmt(tw), fmt(t1)),
                "let fs%d = wsw%d / (2 * %s)" % (k, k, fmt(t1 - tw)),
                "let win = (tt - (tp gt %s) * tp - (tp le %s) * %s) * (tt gt %s) * (tt le %s)"
                % (fmt(tw), fmt(tw), fmt(tw), fmt(tw), fmt(t1)),
                "let vo%d = mean(vom * win) / mean(win)" % k,
                "let il%d = mean(ilm * win) / mean(win)" % k]
        names += ["sw%d" % k, "wsw%d" % k, "fs%d" % k, "vo%d" % k, "il%d" % k]
    ctl += ["print %s > %s" % (" ".join(names), a.results),
            "* exit status 0: a failed measurement leaves the results file unwritten", "quit 0", ".endc", ".end"]
    with open(a.out, "w") as f:
        f.write("\n".join(out[:1] + head + out[1:] + [""] + ctl) + "\n")


if __name__ == "__main__":
    main()
