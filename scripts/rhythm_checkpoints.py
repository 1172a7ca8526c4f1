#!/usr/bin/env python3
"""The RG's use over a training run: `rhyloc eval --out` on chosen checkpoints of a run
folder, and a table of stride.csv's footfall and RG figures at chosen speeds, plus the run's
metrics.csv RG-output columns at those iterations.

    python3 scripts/rhythm_checkpoints.py RUN_DIR 200 400 600 [--speeds 0.3,0.55,1.05,2]
        [--rhyloc target/release/rhyloc] [--robot PROFILE]

Figures go to RUN_DIR/rhythm/iter_N/ (skipped when already there); the table is printed as
markdown, then a second one from each gait.json (the 10 s episode at 1 m/s that gives the
bar's trot score): per-leg duty, the fore legs' mean duty less the hind legs', and the
diagonal and lateral pair agreement whose difference is the trot score.
"""
import json
import argparse
import csv
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("iterations", nargs="+", type=int)
    ap.add_argument("--speeds", default="0.3,0.55,1.05,2")
    ap.add_argument("--rhyloc", default="target/release/rhyloc")
    ap.add_argument("--robot")
    a = ap.parse_args()
    speeds = [float(s) for s in a.speeds.split(",")]
    metrics = {}
    mpath = os.path.join(a.run, "metrics.csv")
    if os.path.exists(mpath):
        for r in csv.DictReader(open(mpath)):
            metrics[int(r["iteration"])] = r
    print("| iteration | env steps | RG out μ / σ / bound (rollout) | speed | footfall Hz | RG Hz "
          "(stance / swing) | bound share | td per cycle | agreement | pattern | duty |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    done = []
    for it in a.iterations:
        ck = os.path.join(a.run, "checkpoints", f"iter_{it:06d}.safetensors")
        if not os.path.exists(ck):
            print(f"no checkpoint {ck}", file=sys.stderr)
            continue
        out = os.path.join(a.run, "rhythm", f"iter_{it}")
        if not os.path.exists(os.path.join(out, "stride.csv")):
            cmd = [a.rhyloc, "eval", "--checkpoint", ck, "--out", out]
            if a.robot:
                cmd += ["--robot", a.robot]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        done.append((it, out))
        rows = {float(r["commanded_vx"]): r for r in csv.DictReader(open(os.path.join(out, "stride.csv")))}
        m = metrics.get(it, {})
        steps = f"{int(m['env_steps']) / 1e6:.2f} M" if m else ""
        rg = (f"{float(m['rg_out_mean']):.2f} / {float(m['rg_out_std']):.2f} / "
              f"{float(m['rg_bound_share']):.2f}") if m and "rg_out_mean" in m else ""
        for v in speeds:
            r = rows.get(v)
            if r is None:
                continue
            f = lambda k, d=2: f"{float(r[k]):.{d}f}" if r[k] else ""
            print(f"| {it} | {steps} | {rg} | {v} | {f('footfall_frequency_hz')} | "
                  f"{f('rg_frequency_hz')} ({f('rg_frequency_stance_hz')} / {f('rg_frequency_swing_hz')}) | "
                  f"{f('rg_bound_share')} | {f('touchdowns_per_rg_cycle')} | {f('rg_agreement')} | "
                  f"{r['pattern']} | {f('duty_factor')} |")

    print()
    print_duty(done)


def print_duty(done):
    """Per-leg duty and pair agreement at 1 m/s (gait.json) for each (iteration, folder)."""
    print("| iteration | duty FR / FL / RR / RL | fore − hind | diagonal | lateral | trot score | pattern |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for it, out in done:
        g = json.load(open(os.path.join(out, "gait.json")))
        d = {leg["leg"]: leg["duty_factor"] for leg in g["legs"]}
        gap = (d["FR"] + d["FL"] - d["RR"] - d["RL"]) / 2
        pairs = g["pairs"]
        # gait.json's own score (written by eval from before it: blank)
        trot = f"{g['trot_score']:.2f}" if "trot_score" in g else ""
        print(f"| {it} | {d['FR']:.2f} / {d['FL']:.2f} / {d['RR']:.2f} / {d['RL']:.2f} | {gap:+.2f} | "
              f"{pairs['diagonal']:.2f} | {pairs['lateral']:.2f} | {trot} | {g['pattern']} |")


if __name__ == "__main__":
    main()
