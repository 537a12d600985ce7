#!/usr/bin/env python3
"""docs/img/noise_rotors.png: rotor speeds over one second of the figure-eight, noise-free and
with the typical estimator noise, for digital() and digital(noise) (docs/smc.md Sec. 8).

    mkdir -p /tmp/noisecsv
    SMCMPC_NOISE_CSV_DIR=/tmp/noisecsv build/<dir>/tests/test_closed_loop_noise \\
        --gtest_filter=ClosedLoopNoise.RotorTracesOverOneSecond
    /usr/bin/python3 docs/plot_noise.py /tmp/noisecsv docs/img
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    src, out = sys.argv[1], sys.argv[2]
    rows = {}
    with open(os.path.join(src, "noise_rotors.csv")) as f:
        for r in csv.DictReader(f):
            key = (r["preset"], r["noise"])
            rows.setdefault(key, []).append(
                [float(r["t_s"])] + [float(r["w%d" % i]) for i in range(1, 5)])
    fig, axes = plt.subplots(2, 2, figsize=(9, 5.2), sharex=True, sharey=True)
    titles = {"digital": "digital()", "noise_aware": "digital(SensorNoise::typical())"}
    for i, preset in enumerate(["digital", "noise_aware"]):
        for j, noise in enumerate(["none", "typical"]):
            ax = axes[i][j]
            d = np.array(rows[(preset, noise)])
            for k in range(4):
                ax.plot(d[:, 0], d[:, 1 + k], lw=0.6, label="rotor %d" % (k + 1))
            dw = np.abs(np.diff(d[:, 1:], axis=0)).mean()
            ax.set_title("%s, %s noise: mean |dw| %.2f rad/s" % (titles[preset], noise, dw),
                         fontsize=8)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel("rotor speed [rad/s]")
            if i == 1:
                ax.set_xlabel("t [s]")
    axes[0][0].legend(fontsize=7, loc="lower left", ncol=4)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "noise_rotors.png"), dpi=80)


if __name__ == "__main__":
    main()
