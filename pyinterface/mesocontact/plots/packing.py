"""Plots of the many-grain scenes (the poured bed, the compaction cycle, the die) as PNG files.

They take the results of :func:`mesocontact.scenes.packings.packing.pack`,
:func:`mesocontact.scenes.packings.packing_sweep.pack_sweep`,
:func:`mesocontact.scenes.packings.compaction.compact` and :func:`mesocontact.scenes.packings.die.die`.

Like :mod:`mesocontact.plots.impacts`: matplotlib's object API on the Agg canvas,
data in, path out, no simulation here.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import NullLocator

__all__ = ["plot_pack", "plot_pack_sweep", "plot_compaction", "plot_die"]


def _figure(ncols, size):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(1, ncols, squeeze=True)


def plot_pack(result, path):
    """Side view of the bed (grains coloured by contact number) and phi(z), slab marked
    (in the box also its walls and the lateral bounds of the measurement window)."""
    c = result.config
    d0 = 2 * c.radius
    z0 = result.floor_top
    fig, (ax, bx) = _figure(2, (9.0, 5.2))

    # side view: x-z projection, back to front so nearer grains (larger y) are on top
    x, r = result.x, result.r
    order = np.argsort(x[:, 1] % c.width)
    xs = (x[order, 0] % c.width) / d0
    if c.box:
        for xw in (0.0, c.width / d0):
            ax.axvline(xw, color="0.3", lw=2)
        for xw in result.window:
            ax.axvline(xw / d0, color="tab:red", ls=":", lw=1)
    zs = (x[order, 2] - z0) / d0
    patches = [Circle((xi, zi), ri / d0) for xi, zi, ri in zip(xs, zs, r[order])]
    col = PatchCollection(patches, cmap="viridis", edgecolor="k", linewidth=0.3)
    col.set_array(np.asarray(result.contacts[order], dtype=float))
    col.set_clim(0, 10)
    ax.add_collection(col)
    fig.colorbar(col, ax=ax, label="contacts per grain", shrink=0.8)
    for zb in result.slab:
        ax.axhline((zb - z0) / d0, color="tab:red", ls="--", lw=1)
    ax.axhline(0, color="0.3", lw=2)
    ax.set_xlim(0, c.width / d0)
    ax.set_ylim(-0.6, (result.surface - z0) / d0 + 1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("height above the floor / d")
    where = "box, flat walls" if c.box else "rough floor, periodic"
    ax.set_title(f"N = {c.n}, Bo = {c.bond:g}, mu = {c.mu:g} ({where})")

    zp = (result.profile_z - z0) / d0
    bx.plot(result.profile_phi, zp, color="tab:blue", lw=1)
    lo, hi = ((zb - z0) / d0 for zb in result.slab)
    bx.axhspan(lo, hi, color="tab:red", alpha=0.12, label="measurement slab")
    bx.axvline(result.packing_fraction, color="tab:red", lw=1,
               label=f"slab phi = {result.packing_fraction:.3f}")
    bx.axhline((result.surface - z0) / d0, color="0.4", ls=":", label="free surface")
    bx.set_ylim(ax.get_ylim())
    bx.set_xlim(0, 1)
    bx.set_xlabel("horizontal solid fraction phi(z)")
    bx.legend(loc="upper right", fontsize=8)
    bx.set_title(f"Z = {result.coordination:.2f} (rattlers excluded)")
    fig.savefig(path, dpi=120)
    return str(path)


def plot_pack_sweep(sweep, path):
    """Packing fraction and coordination of the poured beds against the Bond number,
    one line per rolling coefficient mu_r: every seed (dots) and the mean with the
    seed-to-seed standard deviation (error bars)."""
    c = sweep.config
    fig, (ax, bx) = _figure(2, (10.0, 4.2))
    bonds = sweep.bonds
    ns = sweep.seeds.size
    colours = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange")
    for i, mu_r in enumerate(sweep.rollings):
        colour = colours[i % len(colours)]
        label = "no rolling resistance" if mu_r == 0 else f"rolling mu_r = {mu_r:g}"
        for axis, data in ((ax, sweep.packing_fraction), (bx, sweep.coordination)):
            vals = data[i]
            std = vals.std(axis=-1, ddof=1) if ns > 1 else None
            axis.errorbar(bonds, vals.mean(axis=-1), yerr=std, fmt="o-", color=colour,
                          ms=4, capsize=3, lw=1.2, label=f"{label} (mean of {ns})")
            for k in range(ns):
                axis.plot(bonds, vals[:, k], ".", color=colour, ms=3, alpha=0.45)
    lin = max(float(np.min(bonds[bonds > 0])) if np.any(bonds > 0) else 1.0, 0.1)
    for axis in (ax, bx):
        axis.set_xscale("symlog", linthresh=lin, linscale=0.6)
        axis.set_xticks(bonds, [f"{b:g}" for b in bonds])
        axis.xaxis.set_minor_locator(NullLocator())
        axis.set_xlabel("Bond number Bo = fa / (m0 g)")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    twist = f", twisting mu_o = {c.twisting:g}" if c.twisting > 0 else ""
    where = "box" if c.box else f"rough floor {c.floor_cells}x{c.floor_cells}"
    ax.set_ylabel("packing fraction phi (bulk slab)")
    ax.set_title(f"poured beds: N = {c.n}, {where}, mu = {c.mu:g}{twist}", fontsize=10)
    bx.set_ylabel("contacts per grain Z (rattlers excluded)")
    bx.set_title("coordination in the bulk slab")
    fig.savefig(path, dpi=120)
    return str(path)


def plot_compaction(result, path):
    """Pressure vs volume fraction (loading, unloading), the limit-branch fraction and
    the effective contact stiffness k_eff = 3 pi d (dP/dphi) / Z against k1 and kp."""
    c = result.config
    fig, (ax, bx, cx) = _figure(3, (13.5, 4.4))
    load = result.loading
    for mask, label, style in ((load, "loading", "o-"), (~load, "unloading", "s--")):
        kw = dict(ms=3.5, mfc="none", label=label)
        ax.plot(result.phi[mask], result.pressure[mask], style, **kw)
        bx.plot(result.phi[mask], result.limit_fraction[mask], style, **kw)
        cx.plot(result.phi[mask], result.k_eff[mask], style, **kw)
    ax.axhline(0, color="0.5", lw=0.8)
    top = float(np.nanmax(result.pressure))
    for phi, text in ((result.phi_onset, "onset"), (result.phi_residual, "residual")):
        if np.isfinite(phi):
            ax.axvline(phi, color="0.4", ls=":", lw=1)
            ax.annotate(f"{text}\n{phi:.3f}", (phi, 0.6 * top), ha="right", va="bottom",
                        fontsize=8, xytext=(-3, 0), textcoords="offset points")
    ax.set_xlabel("volume fraction phi")
    ax.set_ylabel("pressure (Pa)")
    ax.set_title(f"irreversible compaction (Bo = {c.bond:g}, beta = {c.beta:g})")
    ax.legend(fontsize=8, loc="upper left")
    bx.set_xlabel("volume fraction phi")
    bx.set_ylabel("fraction of contacts with dmax >= delta_p")
    bx.set_title("contacts that reached the limit branch")
    bx.set_ylim(-0.02, 1.02)
    bx.legend(fontsize=8, loc="upper left")
    for k, name in ((c.k1, "k1"), (c.kp, "kp")):
        cx.axhline(k, color="0.4", ls=":", lw=1)
        cx.annotate(name, (result.phi.min(), k), va="bottom", fontsize=8)
    cx.set_ylim(0, 1.2 * c.kp)
    cx.set_xlabel("volume fraction phi")
    cx.set_ylabel("k_eff = 3 pi d (dP/dphi) / Z  (N/m)")
    cx.set_title("stiffening towards kp")
    cx.legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=120)
    return str(path)


def plot_die(result, path):
    """The die's stress-strain loop (irreversible strain marked) and the forces on its
    walls against strain, with the balance F_floor + F_piston + F_side + M g."""
    c = result.config
    fig, (ax, bx) = _figure(2, (11.0, 4.6))
    load = result.loading
    k = result.peak
    un = np.concatenate([[k], np.flatnonzero(~load)])
    ax.plot(result.strain[load], result.stress[load] / 1e3, "-", color="tab:blue", lw=1.2,
            label="loading")
    ax.plot(result.strain[un], result.stress[un] / 1e3, "--", color="tab:orange", lw=1.2,
            label="unloading")
    ax.plot(result.peak_strain, result.peak_stress / 1e3, "o", color="k", ms=4,
            label=f"peak {result.peak_stress / 1e3:.3g} kPa, limit branch "
                  f"{100 * result.limit_fraction:.0f} %")
    eps = result.irreversible_strain
    ax.axvline(eps, color="tab:red", ls=":", lw=1.2)
    ax.annotate(f"irreversible strain\n{eps:.3f}", (eps, 0.55 * result.peak_stress / 1e3),
                ha="right", va="bottom", fontsize=8, color="tab:red", xytext=(-4, 0),
                textcoords="offset points")
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("axial strain (H0 - z_piston) / H0")
    ax.set_ylabel("piston stress F / (pi R^2)  (kPa)")
    ax.set_title(f"die: N = {c.n}, Bo = {c.bond:g}, beta = {c.beta:g}, wall mu = {c.wall_mu:g}")
    ax.legend(fontsize=8, loc="upper left")

    w = result.weight
    bx.plot(result.strain, result.piston_force, color="tab:blue", lw=1, label="F_piston")
    bx.plot(result.strain, -result.floor_force, color="tab:green", lw=1, label="-F_floor")
    if np.any(result.side_force != 0.0):
        bx.plot(result.strain, -result.side_force, color="tab:purple", lw=1,
                label="-F_side (wall friction)")
    bx.plot(result.strain, result.balance, color="tab:red", lw=1,
            label="F_floor + F_piston + F_side + M g")
    bx.axhline(w, color="0.4", ls=":", lw=1, label=f"weight M g = {w:.3g} N")
    bx.axhline(0, color="0.5", lw=0.8)
    bx.set_xlabel("axial strain")
    bx.set_ylabel("force on the wall, z  (N)")
    bx.set_title("forces on the walls (window averages)")
    bx.legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=120)
    return str(path)
