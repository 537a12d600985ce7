#!/usr/bin/python3
"""Whole-process timings of smcmpc-fly, measured pairwise (hyperfine is not in this image).

    fly_pairwise.py FLY [--rounds N] [--out DIR]

Runs each pair of command lines below alternately, N rounds (A B, B A, A B, ... so that a
change of load hits both), and reports for every process its CPU time (user + system, from
wait4's rusage) and wall time, as medians, and the median of the per-round ratios B / A.
CPU time is the figure to quote on this shared 2-core machine; wall time is printed beside it.

Pairs (Case II, digital preset, the default tolerances):
  rk4-1ms floor  vs  cvode-adams (default)      target ratio <= 3.0
  rk4-1ms floor  vs  arkode-erk                  target ratio <= 2.0
  cvode, no log  vs  cvode --out (CSV + JSON)    target ratio <= 1.25
  cvode, no log  vs  cvode --out --format npy    target ratio <= 1.10
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def run_once(cmd):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    if p.returncode != 0:
        sys.exit(f"fly_pairwise.py: {' '.join(cmd)} exited {p.returncode}: {err.strip()}")
    return ru.ru_utime + ru.ru_stime, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("fly", help="the smcmpc-fly binary (a Release build)")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--out", help="folder for the logs (default: a temporary folder)")
    ap.add_argument("--only", help="comma-separated subset of the pair names: "
                    "cvode,erk,csv,npy")
    args = ap.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="smcmpc_pairwise_")
    base = [args.fly, "--case", "waypoints", "--quiet"]
    pairs = {
        "cvode": ("rk4-1ms", base + ["--integrator", "rk4", "--rk4-step", "1e-3"],
                  "cvode-adams", base, 3.0),
        "erk": ("rk4-1ms", base + ["--integrator", "rk4", "--rk4-step", "1e-3"],
                "arkode-erk", base + ["--integrator", "arkode-erk"], 2.0),
        "csv": ("no log", base, "--out (csv)", base + ["--out", os.path.join(out, "csv")], 1.25),
        "npy": ("no log", base, "--out --format npy",
                base + ["--out", os.path.join(out, "npy"), "--format", "npy"], 1.10),
    }
    only = set(args.only.split(",")) if args.only else set(pairs)
    print(f"{args.rounds} rounds per pair, load average {os.getloadavg()[0]:.2f} at the start")
    for name, (la, a, lb, b, target) in pairs.items():
        if name not in only:
            continue
        run_once(a)  # warm the page cache and the binary
        run_once(b)
        ca, cb, wa, wb, ratios, wratios = [], [], [], [], [], []
        for i in range(args.rounds):
            order = [(a, ca, wa), (b, cb, wb)] if i % 2 == 0 else [(b, cb, wb), (a, ca, wa)]
            for cmd, cpu, wall in order:
                c, w = run_once(cmd)
                cpu.append(c)
                wall.append(w)
            ratios.append(cb[-1] / ca[-1])
            wratios.append(wb[-1] / wa[-1])
        med = statistics.median
        r = med(ratios)
        print(f"{name:6s} {la:>12s}: CPU {1e3 * med(ca):7.1f} ms (wall {1e3 * med(wa):7.1f})  "
              f"{lb:>18s}: CPU {1e3 * med(cb):7.1f} ms (wall {1e3 * med(wb):7.1f})  "
              f"ratio CPU {r:5.2f} (wall {med(wratios):5.2f}), target <= {target:.2f}: "
              f"{'met' if r <= target else 'NOT met'}")
    if not args.out:
        shutil.rmtree(out, ignore_errors=True)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
