"""The calibration figure: measured restitution, the fitted curve and the LAMMPS check.

Takes the dict of :func:`mesocontact.scenes.calibrations.calibration.figure_data` and a file
path, draws with matplotlib's object API and returns the path. Top panel: e
against approach speed (log axis, chi = v_i/v_p on the top axis), the data as
filled dots (sticking points at e = 0 as crosses), the fitted curve as a line,
the LAMMPS run of the fitted ``pair_coeff`` as open circles, the fitted
sticking window shaded. Bottom panel: data and LAMMPS minus the fit.
"""

from __future__ import annotations

import numpy as np

from .impacts import LAMMPS_STYLE, _figure, _save

__all__ = ["plot_calibration"]


def plot_calibration(d, path="calibration.png"):
    """Draw the calibration figure (module docstring) into ``path``; returns the path."""
    fig, axes = _figure(2, 1, size=(7.2, 6.6))
    top, bottom = axes[0, 0], axes[1, 0]
    fig.get_layout_engine().set(hspace=0.02)
    v, e, stuck = np.asarray(d["velocity"]), np.asarray(d["e"]), np.asarray(d["stuck"])
    window = d.get("window")
    for ax in (top, bottom):
        if window is not None:
            ax.axvspan(*window, color="0.88", zorder=0,
                       label="fitted sticking window" if ax is top else None)
        ax.set_xscale("log")
    if d.get("true_velocity") is not None:
        top.plot(d["true_velocity"], d["true_e"], "--", color="0.45", lw=1.2,
                 label=d.get("true_label", "true curve"))
    top.plot(d["line_velocity"], d["line_e"], "k-", lw=1.6, label=d["fit_label"])
    top.plot(v[~stuck], e[~stuck], "o", color="tab:blue", ms=4.5, label="data")
    if stuck.any():
        top.plot(v[stuck], e[stuck], "x", color="tab:blue", ms=6, mew=1.5,
                 label="data: stuck (e = 0)")
    check = d.get("check")
    if check is not None:
        top.plot(check["velocity"], check["e"], color="tab:red",
                 label=f"LAMMPS, fitted pair_coeff (dt = t$_c$(k$_p$)/{check['steps_per_tc']:g})",
                 **LAMMPS_STYLE)
    top.set_ylabel("e")
    top.set_ylim(-0.03, 1.08)
    top.tick_params(labelbottom=False)
    top.legend(fontsize=8, loc="lower left")
    if d.get("v_p"):
        vp = float(d["v_p"])
        sec = top.secondary_xaxis("top", functions=(lambda x: x / vp, lambda c: c * vp))
        sec.set_xlabel(r"$\chi = v_i / v_p$ (fitted $v_p$)")
    if d.get("text"):
        top.text(0.985, 0.1, d["text"], transform=top.transAxes, ha="right", va="bottom",
                 fontsize=6.8, family="monospace", multialignment="left",
                 bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))

    bottom.axhline(0.0, color="k", lw=1.0)
    bottom.plot(v, e - d["fit_at_data"], "o", color="tab:blue", ms=4, label="data - fit")
    if check is not None:
        bottom.plot(check["velocity"], check["e"] - d["fit_at_data"], color="tab:red",
                    label=f"LAMMPS - fit (max {check['max_diff_fit']:.1e})", **LAMMPS_STYLE)
    bottom.set_xlabel(d.get("xlabel", r"approach speed $v_i^\infty$ (m/s)"))
    bottom.set_ylabel("difference")
    bottom.legend(fontsize=8, loc="best")
    if d.get("title"):
        fig.suptitle(d["title"], fontsize=11)
    return _save(fig, path)
