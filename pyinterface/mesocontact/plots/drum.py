"""The rotating drum's plot: the dynamic angle of repose against the Bond number,
and the angle through each run (data in, path out, no simulation here)."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_drum"]


def plot_drum(results, path):
    """``results``: DrumResult per Bond number (:func:`mesocontact.scenes.packings.drum.drum_sweep`)."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    held = [r for r in results if not r.carried]
    bonds = np.array([r.config.bond for r in held])
    angles = np.array([r.angle for r in held])
    spread = np.array([r.angle_std for r in held])
    ax1.errorbar(bonds, angles, yerr=spread, marker="o", capsize=3, label="angle +- std")
    for r in results:
        if r.carried:
            ax1.axvline(r.config.bond, color="C3", ls=":", label=f"Bo = {r.config.bond:g}: "
                        "carried round")
    ax1.legend(fontsize=8)
    ax1.set_xlabel("Bond number Bo = fa / (m0 g)")
    ax1.set_ylabel("dynamic angle of repose (deg)")
    c = results[0].config
    ax1.set_title(f"{c.n} grains, drum R = {c.drum_radius:g} a, Fr = {c.froude:.3g}")
    for r in results:
        ax2.plot(r.time, r.angle_series, label=f"Bo = {r.config.bond:g}")
        ax2.axvline(r.time[r.measured][0], color="0.8", lw=0.8)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("azimuth of the centre of mass (deg)")
    ax2.legend(fontsize=8)
    ax2.set_title("measured right of the grey line")
    fig.savefig(path, dpi=120)
    return path
