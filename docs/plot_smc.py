#!/usr/bin/python3
"""Plots for docs/smc.md from the CSV files test_smc writes.

    mkdir -p /tmp/smccsv
    SMCMPC_SMC_CSV_DIR=/tmp/smccsv build/<dir>/tests/test_smc
    /usr/bin/python3 docs/plot_smc.py /tmp/smccsv docs/img
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LAMBDA = 5.0
DPI = 72


def load(folder, name):
    with open(os.path.join(folder, name + ".csv")) as f:
        rows = list(csv.DictReader(f))
    out = {k: [] for k in rows[0]}
    for r in rows:
        for k, v in r.items():
            try:
                out[k].append(float(v))
            except ValueError:
                out[k].append(v)
    return out


def window(d, t0, t1):
    idx = [i for i, t in enumerate(d["t"]) if t0 <= t <= t1]
    return {k: [v[i] for i in idx] for k, v in d.items()}


def save(fig, out, name):
    fig.tight_layout()
    path = os.path.join(out, name)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print("wrote", path, os.path.getsize(path), "bytes")


def chatter(src, out):
    paper = load(src, "sampled_paper_step")
    fix = load(src, "sampled_fix_step")
    cont = load(src, "cont_step")
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    for d, label, style in ((paper, "paper law, 1 kHz ZOH", "r.-"),
                            (fix, "SmcOptions::sampled(1 ms)", "b.-"),
                            (cont, "continuous (in the RHS)", "k--")):
        w = window(d, 2.0, 2.02)
        ax[0].plot([1e3 * (t - 2.0) for t in w["t"]], w["tau_phi"], style, label=label, ms=3,
                   lw=0.8)
    ax[0].set_xlabel("t - 2 s [ms]")
    ax[0].set_ylabel("tau_phi command [N m]")
    ax[0].set_title("after the transient: torque per tick")
    ax[0].legend(fontsize=7)
    for d, label, style in ((paper, "paper law, 1 kHz", "r-"), (fix, "sampled(1 ms)", "b-"),
                            (cont, "continuous", "k--")):
        w = window(d, 0.0, 1.5)
        ax[1].plot(w["t"], w["e_phi"], style, label=label, lw=1)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("e_phi [rad]")
    ax[1].set_title("combined step: roll error")
    ax[1].legend(fontsize=7)
    save(fig, out, "smc_chatter.png")


def rate_sweep(src, out):
    d = load(src, "rate_sweep")
    order = sorted(range(len(d["rate_hz"])), key=lambda i: d["rate_hz"][i])
    r = [d["rate_hz"][i] for i in order]
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.plot(r, [d["factor"][i] for i in order], "k.-", label="one-step factor 1 - T(lambda + 2 k mu/pi)")
    ax.axhline(-1.0, color="gray", ls=":")
    ax.plot(r, [d["alternation_share"][i] for i in order], "ro", mfc="none",
            label="measured: share of ticks where tau_phi flips sign")
    ax.plot(r, [d["saturation_share"][i] for i in order], "b+",
            label="measured: share of ticks with a clipped rotor")
    ax.set_xlabel("sample rate [Hz] (paper gains, mu = 10)")
    ax.set_ylim(-2.5, 1.2)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("predicted boundary (factor = -1) vs. simulation on the plant")
    save(fig, out, "smc_rate_sweep.png")


def steps(src, out):
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    for k, (name, col, unit) in enumerate((("cont_roll_step", "e_phi", "rad"),
                                           ("cont_alt_step", "e_z", "m"))):
        d = window(load(src, name), 0.0, 1.5)
        e = [abs(v) for v in d[col]]
        e0 = e[0]
        ax[k].semilogy(d["t"], e, "b-", label="|e| simulated")
        ax[k].semilogy(d["t"], [e0 * math.exp(-LAMBDA * t) for t in d["t"]], "k--",
                       label="|e(0)| exp(-lambda t), Eq. (26)")
        s = [abs(v) for v in d[col.replace("e_", "s_")]]
        ax[k].semilogy(d["t"], [max(v, 1e-9) for v in s], "g-", lw=0.7, label="|s|")
        ax[k].set_xlabel("t [s]")
        ax[k].set_ylabel("[%s], [%s/s]" % (unit, unit))
        ax[k].set_ylim(1e-6, 10)
        ax[k].set_title(("roll step 0.2 rad" if k == 0 else "altitude step 0.3 m") +
                        " (continuous law)")
        ax[k].legend(fontsize=7)
    save(fig, out, "smc_steps.png")


def disturbance(src, out):
    cont = window(load(src, "dist_cont"), 19.9, 25.0)
    samp = window(load(src, "dist_sampled"), 19.9, 25.0)
    bounds = load(src, "dist_bounds")
    b = {(v, a): e for v, a, e in zip(bounds["variant"], bounds["axis"], bounds["bound"])}
    fig, ax = plt.subplots(1, 3, figsize=(10, 3.0))
    for k, (col, axis, unit) in enumerate((("e_phi", "roll", "rad"), ("e_theta", "pitch", "rad"),
                                           ("e_z", "altitude", "m"))):
        ax[k].plot(cont["t"], cont[col], "k-", lw=1, label="continuous")
        ax[k].plot(samp["t"], samp[col], "b-", lw=1, label="sampled(1 ms)")
        for v, style in (("continuous", "k:"), ("sampled", "b:")):
            ax[k].axhline(b[(v, axis)], color=style[0], ls=":", lw=1)
            ax[k].axhline(-b[(v, axis)], color=style[0], ls=":", lw=1)
        ax[k].set_title("%s error under Eqs. (65)-(66)" % axis, fontsize=9)
        ax[k].set_xlabel("t [s]")
        ax[k].set_ylabel("[%s]" % unit)
        ax[k].ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    ax[0].legend(fontsize=7)
    save(fig, out, "smc_disturbance.png")


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "/tmp/smccsv"
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "img")
    os.makedirs(out, exist_ok=True)
    chatter(src, out)
    rate_sweep(src, out)
    steps(src, out)
    disturbance(src, out)


if __name__ == "__main__":
    main()
