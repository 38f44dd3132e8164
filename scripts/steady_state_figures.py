#!/usr/bin/env python3
"""Steady-state figures of the shipped configs (README "Exact steady state"): for each config,
the worst |vo/vo* - 1| and |fs/fs* - 1| over the segments of S2, in three runs:

  event-located  noise-free, switching instants located (continuous comparator; the config gets
                 simulation.event_located = true and noise.power = 0, so the design is made for
                 that loop)
  50 fs          noise-free (noise.power = 0), the controller sampled at f_ctrl = 50 fs
                 (firmware.f_ctrl and simulation.controller_period both set, which either
                 version accepts)
  noise          the config's own noise and rate (what `synth` validates)

Usage: steady_state_figures.py NEW_BINARY [BEFORE_BINARY] > table.md
BEFORE_BINARY is a build of an earlier commit (the README's "before" is 87bb8e7, the commit before
issue 9). Standard library only; runs each simulation in a scratch folder it removes.
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIGS = ["paper", "usb_3v3to5", "auto_12to24", "telecom_24to48", "led_5to12", "ev_500to800",
           "lv_12to24", "ev_400to800"]
UNITS = {"Hz": 1.0, "kHz": 1e3, "MHz": 1e6}


def fs_of(cfg):
    fs = cfg["controller"]["fs"]
    if isinstance(fs, str):
        value, unit = fs.split()
        return float(value) * UNITS[unit]
    return float(fs)


def worst(binary, cfg, extra_args):
    with tempfile.TemporaryDirectory() as scratch:
        path = os.path.join(scratch, "config.json")
        with open(path, "w") as f:
            json.dump(cfg, f)
        out = os.path.join(scratch, "out")
        run = subprocess.run([binary, "simulate", path, "-s", "S2", "-o", out, "-q", "--decimation", "1000000"]
                             + extra_args, capture_output=True, text=True)
        if run.returncode != 0:
            return None, None, run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "exit %d" % run.returncode
        with open(os.path.join(out, "S2_metrics.json")) as f:
            metrics = json.load(f)
    vo_ref = None
    fs = fs_of(cfg)
    vo_dev = fs_dev = 0.0
    for seg in metrics["segments"]:
        vo_ref = seg["vo_mean"] - seg["vo_error"]
        vo_dev = max(vo_dev, abs(seg["vo_error"]) / vo_ref)
        fs_dev = max(fs_dev, abs(seg["fs_avg"] / fs - 1.0))
    return vo_dev, fs_dev, None


def variants(name):
    with open(os.path.join(HERE, "..", "configs", name + ".json")) as f:
        base = json.load(f)
    fs = fs_of(base)
    # Noise-free runs get a noise-free design (simulation.noise.power = 0): the calibration is
    # for the loop as it runs, and the paper's noise alone moves fs by 20 %.
    quiet = json.loads(json.dumps(base))
    quiet.setdefault("simulation", {}).setdefault("noise", {})["power"] = 0
    event = json.loads(json.dumps(quiet))
    event["simulation"]["event_located"] = True
    at50 = json.loads(json.dumps(quiet))
    at50["firmware"] = dict(at50.get("firmware", {}), f_ctrl=50.0 * fs)
    at50.setdefault("simulation", {})["controller_period"] = 1.0 / (50.0 * fs)
    at50["simulation"]["Ts"] = 1.0 / (50.0 * fs)
    return [("event-located", event, ["--no-noise", "--event-located"]),
            ("50 fs", at50, ["--no-noise"]),
            ("noise", base, [])]


def cell(binary, cfg, args):
    vo, fs, err = worst(binary, cfg, args)
    if err is not None:
        return "fails: " + err[:60]
    return "%.3g %% / %.3g %%" % (100 * vo, 100 * fs)


def main():
    new = sys.argv[1]
    before = sys.argv[2] if len(sys.argv) > 2 else None
    runs = ["event-located", "50 fs", "noise"]
    header = "| config | " + " | ".join(
        ("%s: before → after" % r) if before else r for r in runs) + " |"
    print("Worst |vo/vo* − 1| / |fs/fs* − 1| over the S2 segments:\n")
    print(header)
    print("|---" * (len(runs) + 1) + "|")
    for name in CONFIGS:
        cells = []
        for _, cfg, args in variants(name):
            after = cell(new, cfg, args)
            cells.append((cell(before, cfg, args) + " → " + after) if before else after)
        print("| `%s` | %s |" % (name, " | ".join(cells)), flush=True)


if __name__ == "__main__":
    main()
