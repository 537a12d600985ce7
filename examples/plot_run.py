#!/usr/bin/python3
"""Turns smcmpc-fly's logs (CSV, or .npy from --format npy) into the paper's figures (PNG).

    plot_run.py RUN.csv|RUN.npy [RUN2.csv ...] [--out DIR] [--prefix NAME] [--dpi N]

For each log (and the JSON summary beside it, if present) it writes <name>_path3d.png,
<name>_position.png, <name>_angles.png, <name>_effort.png, <name>_thrusts.png and
<name>_virtual.png (Figs. 3-8 / 9-14 of the paper). Without matplotlib it says so and exits 0,
so that a build target calling it still succeeds.
"""
import argparse
import csv
import json
import os
import sys


def load(path):
    if path.endswith(".npy"):
        # NumPy's own reader: a structured array, one float64 field per CSV column.
        import numpy as np

        a = np.load(path)
        return {name: a[name].tolist() for name in a.dtype.names}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols = {h: [] for h in header}
        for row in reader:
            if len(row) != len(header):
                break  # a run cut short may end in a partial row
            for h, v in zip(header, row):
                cols[h].append(v)
    data = {}
    for h, vals in cols.items():
        try:
            data[h] = [float(v) for v in vals]
        except ValueError:
            data[h] = vals
    return data


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("csv", nargs="+", help="log(s) written by smcmpc-fly --out: .csv or .npy")
    ap.add_argument("--out", help="folder for the PNGs (default: beside each CSV)")
    ap.add_argument("--prefix", help="file name prefix (default: the CSV's stem and folder)")
    ap.add_argument("--dpi", type=int, default=110)
    ap.add_argument("--tmin", type=float, help="plot only t >= TMIN [s] (e.g. to see the chatter)")
    ap.add_argument("--tmax", type=float, help="plot only t <= TMAX [s]")
    ap.add_argument("--only", help="comma-separated subset of path3d,position,angles,effort,"
                    "thrusts,virtual")
    args = ap.parse_args()

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)
    except ImportError as e:
        print(f"plot_run.py: matplotlib is not available ({e}); skipping the plots. "
              "Install python3-matplotlib to get them.")
        return 0

    for path in args.csv:
        if not os.path.exists(path):
            print(f"plot_run.py: {path} not found, skipped", file=sys.stderr)
            continue
        d = load(path)
        if d.get("t") and (args.tmin is not None or args.tmax is not None):
            lo = args.tmin if args.tmin is not None else -float("inf")
            hi = args.tmax if args.tmax is not None else float("inf")
            keep = [i for i, tv in enumerate(d["t"]) if lo <= tv <= hi]
            d = {h: [v[i] for i in keep] for h, v in d.items()}
        if not d.get("t"):
            print(f"plot_run.py: {path} has no rows, skipped", file=sys.stderr)
            continue
        meta = {}
        jpath = os.path.splitext(path)[0] + ".json"
        if os.path.exists(jpath):
            with open(jpath) as f:
                meta = json.load(f)
        cfg = meta.get("config", {})
        umin, umax = cfg.get("u_min", -0.2), cfg.get("u_max", 0.2)
        tmax = cfg.get("rotor_thrust_max_N", 0.74 * 9.81 / 2)
        title = (f"{meta.get('case', '?')} / {meta.get('preset', '?')} "
                 f"({cfg.get('inner_mode', '?')} inner loop)")
        outdir = args.out or os.path.dirname(os.path.abspath(path))
        os.makedirs(outdir, exist_ok=True)
        stem = args.prefix or (os.path.basename(os.path.dirname(os.path.abspath(path))) + "_" +
                               os.path.splitext(os.path.basename(path))[0])
        t = d["t"]
        written = []

        only = set(args.only.split(",")) if args.only else None

        def save(fig, name):
            if only is not None and name not in only:
                plt.close(fig)
                return
            fig.suptitle(title, fontsize=10)
            fig.tight_layout()
            p = os.path.join(outdir, f"{stem}_{name}.png")
            fig.savefig(p, dpi=args.dpi)
            plt.close(fig)
            written.append(p)

        def sub(a, b):
            return [x - y for x, y in zip(a, b)]

        # Fig. 3 / 9: 3-D path against the reference.
        fig = plt.figure(figsize=(6, 5))
        ax = fig.add_subplot(111, projection="3d")
        ax.plot(d["x_r"], d["y_r"], d["z_r"], "r--", lw=1, label="reference")
        ax.plot(d["x"], d["y"], d["z"], "b-", lw=1, label="quadcopter")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend()
        save(fig, "path3d")

        # Fig. 4 / 10: positions and their errors.
        fig, axs = plt.subplots(3, 2, figsize=(9, 6.5), sharex=True)
        for i, c in enumerate("xyz"):
            axs[i, 0].plot(t, d[c + "_r"], "r--", lw=1, label="reference")
            axs[i, 0].plot(t, d[c], "b-", lw=1, label="actual")
            axs[i, 0].set_ylabel(f"{c} [m]")
            axs[i, 1].plot(t, sub(d[c], d[c + "_r"]), "k-", lw=1)
            axs[i, 1].set_ylabel(f"e_{c} [m]")
        axs[0, 0].legend(fontsize=8)
        axs[2, 0].set_xlabel("t [s]")
        axs[2, 1].set_xlabel("t [s]")
        save(fig, "position")

        # Fig. 5 / 11: Euler-angle tracking errors.
        fig, axs = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
        for ax, (c, r, lab) in zip(axs, [("phi", "phi_r", "e_phi"), ("theta", "theta_r", "e_theta"),
                                         ("psi", "psi_r", "e_psi")]):
            ax.plot(t, sub(d[c], d[r]), "b-", lw=0.8)
            ax.set_ylabel(f"{lab} [rad]")
        axs[-1].set_xlabel("t [s]")
        save(fig, "angles")

        # Fig. 6 / 12: control effort (achieved wrench; commanded dashed).
        fig, axs = plt.subplots(4, 1, figsize=(8, 7), sharex=True)
        for ax, (c, lab) in zip(axs, [("tau_phi", "tau_phi [N m]"), ("tau_theta", "tau_theta [N m]"),
                                      ("tau_psi", "tau_psi [N m]"), ("Fz", "F_z [N]")]):
            ax.plot(t, d[c + "_cmd"], color="0.6", ls="--", lw=0.6, label="commanded")
            ax.plot(t, d[c], "b-", lw=0.8, label="achieved")
            ax.set_ylabel(lab)
        axs[0].legend(fontsize=8)
        axs[-1].set_xlabel("t [s]")
        save(fig, "effort")

        # Fig. 7 / 13: rotor thrusts b w_i^2 with the clip m g / 2 (ERRATA E8).
        fig, axs = plt.subplots(4, 1, figsize=(8, 7), sharex=True)
        for i, ax in enumerate(axs):
            ax.plot(t, d[f"T{i + 1}"], "b-", lw=0.6)
            ax.axhline(tmax, color="r", ls="--", lw=0.8)
            ax.axhline(0.0, color="r", ls="--", lw=0.8)
            ax.set_ylabel(f"T{i + 1} [N]")
        axs[-1].set_xlabel("t [s]")
        save(fig, "thrusts")

        # Fig. 8 / 14: virtual controls with the box of Eq. (62).
        fig, axs = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
        for ax, c in zip(axs, ["u_x", "u_y"]):
            ax.plot(t, d[c], "b-", lw=0.8)
            ax.axhline(umin, color="r", ls="--", lw=0.8)
            ax.axhline(umax, color="r", ls="--", lw=0.8)
            ax.set_ylabel(c)
        axs[-1].set_xlabel("t [s]")
        save(fig, "virtual")

        print(f"plot_run.py: {path} -> {len(written)} figures in {outdir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
