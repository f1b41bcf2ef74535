#!/usr/bin/python3
"""Figures of `dstmd analyze DIR` (README "Analysis"): reads DIR/analysis/flow_curve.csv,
power.csv and torque.csv and writes PNGs beside them:

  flow_curve.png   sigma_xy, its normal and symmetric tangential parts against the rate
                   (log-log, 1-sigma error bars), with sigma ~ rate^2 for reference
  coordination.png z with and without rattlers against the rate (z_J = 3 marked)
  power.png        1/beta = T_e / tau_e (hollow where the fluctuation relation is not linear,
                   chi^2/dof > 3) and P(p_t < 0) with its two parts against the rate

Needs Debian's python3-matplotlib and python3-numpy (/usr/bin/python3).
Usage: /usr/bin/python3 scripts/figures.py DIR
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def table(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        comments = 0
        for line in f:
            if not line.startswith("#"):
                break
            comments += 1
    # genfromtxt would take a leading comment line for the header: skip them first.
    data = np.genfromtxt(path, delimiter=",", names=True, skip_header=comments)
    return np.atleast_1d(data)


def rate_axis(ax, ylabel, log_y=False):
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(r"shear rate $\dot\gamma$")
    ax.set_ylabel(ylabel)


def save(fig, out):
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def curves(data):
    return sorted(set(int(c) for c in data["curve"]))


def flow_curve(data, out):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for c in curves(data):
        d = data[data["curve"] == c]
        tag = f" (curve {c})" if len(curves(data)) > 1 else ""
        for name, label, marker in [("sigma_xy", r"$\sigma_{xy}$", "o"),
                                    ("sigma_n_xy", r"$\sigma_{xy,n}$", "s"),
                                    ("sigma_t_sym", r"$(\sigma_{xy,t}+\sigma_{yx,t})/2$", "^")]:
            ax.errorbar(d["rate"], d[name], yerr=d[name + "_error"], marker=marker, ls="-",
                        ms=4, capsize=2, label=label + tag)
        r = np.array(sorted(d["rate"]))
        ref = d["sigma_xy"][np.argmin(d["rate"])] * (r / r[0]) ** 2
        ax.plot(r, ref, "k:", lw=1, label=r"$\propto \dot\gamma^2$ (Bagnold)")
    rate_axis(ax, "shear stress", log_y=True)
    ax.legend(fontsize=7)
    save(fig, out)


def coordination(data, out):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for c in curves(data):
        d = data[data["curve"] == c]
        ax.errorbar(d["rate"], d["z"], yerr=d["z_error"], marker="o", capsize=2, label="z")
        ax.errorbar(d["rate"], d["z_no_rattlers"], yerr=d["z_no_rattlers_error"], marker="s",
                    capsize=2, label="z without rattlers")
    ax.axhline(3.0, color="k", ls=":", lw=1, label=r"$z_J = 3$")
    rate_axis(ax, "coordination number")
    ax.legend(fontsize=8)
    save(fig, out)


def power(data, out):
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 4.0))
    for c in curves(data):
        d = data[data["curve"] == c]
        # Hollow: the fluctuation relation is not linear there (chi^2/dof > 3).
        good = d["linearity_per_dof"] <= 3
        a.errorbar(d["rate"][good], d["inverse_beta"][good], yerr=d["inverse_beta_error"][good],
                   marker="o", ls="", capsize=2, color="C0", label="linear FR")
        a.errorbar(d["rate"][~good], d["inverse_beta"][~good],
                   yerr=d["inverse_beta_error"][~good], marker="o", mfc="none", ls="", capsize=2,
                   color="C0", label=r"FR not linear ($\chi^2$/dof > 3)")
        a.legend(fontsize=8)
        b.errorbar(d["rate"], d["p_t_negative"], yerr=d["p_t_negative_error"], marker="o",
                   capsize=2, label=r"$P(p_t<0)$")
        b.errorbar(d["rate"], d["couple_negative_rate_positive"],
                   yerr=d["couple_negative_rate_positive_error"], marker="s", capsize=2,
                   label=r"$P(\delta\sigma<0, \dot\gamma>0)$")
        b.errorbar(d["rate"], d["rate_negative_couple_positive"],
                   yerr=d["rate_negative_couple_positive_error"], marker="^", capsize=2,
                   label=r"$P(\dot\gamma<0, \delta\sigma>0)$")
    rate_axis(a, r"$1/\beta = T_e/\tau_e$", log_y=True)
    rate_axis(b, "probability")
    b.legend(fontsize=8)
    save(fig, out)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = os.path.join(sys.argv[1], "analysis")
    flow = table(os.path.join(out, "flow_curve.csv"))
    if flow is None:
        sys.exit(f"no {out}/flow_curve.csv: run `dstmd analyze {sys.argv[1]}` first")
    written = []
    flow_curve(flow, os.path.join(out, "flow_curve.png"))
    coordination(flow, os.path.join(out, "coordination.png"))
    written += ["flow_curve.png", "coordination.png"]
    pw = table(os.path.join(out, "power.csv"))
    if pw is not None and pw.size > 0 and "inverse_beta" in pw.dtype.names:
        power(pw, os.path.join(out, "power.png"))
        written.append("power.png")
    print("wrote " + ", ".join(os.path.join(out, w) for w in written))


if __name__ == "__main__":
    main()
