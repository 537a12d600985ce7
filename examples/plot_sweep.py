#!/usr/bin/python3
"""Plots a merged smcmpc-sweep folder (runs.csv + summary.json): histograms per metric, and each
metric against each varied parameter (failed runs in red).

    plot_sweep.py DIR [--out DIR/plots] [--prefix NAME] [--metrics a,b,...] [--dpi N]

Writes <prefix>histograms.png (one panel per metric) and <prefix>vs_<metric>.png (one panel per
varied parameter) for the metrics chosen (default: the IAEs of x, y, z, the RMS and maximum
position errors, the saturated share of ticks and the 99th percentile of the rotor speed steps).
A run succeeded when summary.json's criterion holds (ok and position RMS <= the bound). Without
matplotlib it says so and exits 0, so that `smcmpc-sweep merge` still succeeds.
"""
import argparse
import csv
import json
import math
import os
import sys

DEFAULT_METRICS = [
    "iae_x",
    "iae_y",
    "iae_z",
    "position_error_rms_m",
    "position_error_max_m",
    "rotor_saturation_fraction",
    "rotor_delta_p99_rad_s",
]


def load(folder):
    with open(os.path.join(folder, "runs.csv"), newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [r for r in reader if len(r) == len(header)]
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    cols = {h: [r[i] for r in rows] for i, h in enumerate(header)}
    return header, cols, summary


def floats(values):
    out = []
    for v in values:
        try:
            out.append(float(v))
        except ValueError:
            out.append(float("nan"))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("folder", help="a merged smcmpc-sweep folder (runs.csv, summary.json)")
    ap.add_argument("--out", help="folder for the PNGs (default FOLDER/plots)")
    ap.add_argument("--prefix", default="", help="file name prefix")
    ap.add_argument("--metrics", help="comma-separated metric columns (default: %s)" %
                    ",".join(DEFAULT_METRICS))
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--title", help="a title line above every figure")
    args = ap.parse_args()

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_sweep.py: matplotlib not found (apt-get install python3-matplotlib): no plots")
        return 0

    header, cols, summary = load(args.folder)
    out = args.out or os.path.join(args.folder, "plots")
    os.makedirs(out, exist_ok=True)
    first_metric = header.index("iae_x")
    params = header[2:first_metric]
    metrics = args.metrics.split(",") if args.metrics else DEFAULT_METRICS
    metrics = [m for m in metrics if m in cols and any(math.isfinite(v) for v in floats(cols[m]))]
    bound = summary["criterion"]["position_error_rms_max_m"]
    rms = floats(cols["position_error_rms_m"])
    good = [ok == "1" and r <= bound for ok, r in zip(cols["ok"], rms)]
    title = args.title or "%s: %d runs, %.1f %% succeeded (ok, position RMS <= %g m)" % (
        summary.get("scenario") or os.path.basename(os.path.normpath(args.folder)),
        len(good), 100.0 * summary["success_rate"], bound)
    written = []

    def grid(n):
        ncols = min(n, 4)
        nrows = (n + ncols - 1) // ncols
        fig, axes = plt.subplots(nrows, ncols, figsize=(3.2 * ncols, 2.5 * nrows + 0.5),
                                 squeeze=False)
        for ax in axes.flat[n:]:
            ax.set_visible(False)
        return fig, list(axes.flat)

    def clip_top(values):
        # The axis ends above the 99th percentile: a few diverged runs (|error| up to the
        # divergence limit) would flatten every other point; they are drawn at the top edge.
        v = sorted(x for x in values if math.isfinite(x))
        if not v:
            return float("inf")
        hi = v[min(len(v) - 1, int(0.99 * len(v)))]
        lo = v[0]
        top = hi + 0.25 * (hi - lo) if hi > lo else hi + 1e-12 + abs(hi) * 0.1
        return top if v[-1] > top else float("inf")

    fig, axes = grid(len(metrics))
    for ax, m in zip(axes, metrics):
        v = [x for x in floats(cols[m]) if math.isfinite(x)]
        top = clip_top(v)
        beyond = sum(1 for x in v if x > top)
        ax.hist([min(x, top) for x in v], bins=40, color="tab:blue")
        ax.set_title(m + (" (%d beyond, at the right edge)" % beyond if beyond else ""),
                     fontsize=8)
        ax.tick_params(labelsize=7)
        if m == "position_error_rms_m":
            ax.axvline(bound, color="tab:red", lw=1)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = os.path.join(out, args.prefix + "histograms.png")
    fig.savefig(path, dpi=args.dpi)
    plt.close(fig)
    written.append(path)

    for m in metrics if params else []:
        y = floats(cols[m])
        top = clip_top(y)
        y = [min(b, top) if math.isfinite(b) else b for b in y]
        fig, axes = grid(len(params))
        for ax, p in zip(axes, params):
            x = floats(cols[p])
            ok_x = [a for a, g in zip(x, good) if g]
            ok_y = [b for b, g in zip(y, good) if g]
            bad_x = [a for a, g in zip(x, good) if not g]
            bad_y = [b if math.isfinite(b) else float("nan") for b, g in zip(y, good) if not g]
            ax.scatter(ok_x, ok_y, s=4, color="tab:blue", label="succeeded")
            if bad_x:
                ax.scatter(bad_x, bad_y, s=8, color="tab:red", label="failed")
            ax.set_xlabel(p, fontsize=8)
            ax.set_ylabel(m + (" (clipped)" if math.isfinite(top) else ""), fontsize=8)
            ax.tick_params(labelsize=7)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        path = os.path.join(out, "%svs_%s.png" % (args.prefix, m))
        fig.savefig(path, dpi=args.dpi)
        plt.close(fig)
        written.append(path)
    print("plot_sweep.py: wrote %d figures to %s" % (len(written), out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
