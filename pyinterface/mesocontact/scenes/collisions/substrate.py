"""Cold spray: a grain hitting a large frozen grain or a plane wall, deposition against
impact velocity.

Two sticking regimes are expected: adhesion sticking at low speed, below about
v_f^a = fa/sqrt(mr kca) (eq. 20), and the plastic window chi_c1 <= chi <= chi_c2
(eqs. 31, 35) at high speed. The impacts are
:func:`mesocontact.scenes.sweeps.restitution_sweep` with a frozen partner (or a wall).
"""

from __future__ import annotations

import numpy as np

from ... import theory
from ...params import REFERENCE_DENSITY, REFERENCE_RADIUS, Params
from .sweeps import ADHESIVE_STEPS_PER_TC, Grains, exact_sweep, restitution_sweep

__all__ = ["substrate", "sticking_intervals"]


def sticking_intervals(x, stuck):
    """Maximal runs of ``stuck`` as ``[(x_first, x_last), ...]`` over sorted ``x``."""
    x = np.asarray(x, dtype=float)
    s = np.asarray(stuck, dtype=bool)
    runs, start = [], None
    for i, flag in enumerate(s):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == s.size - 1):
            end = i if flag else i - 1
            runs.append((float(x[start]), float(x[end])))
            start = None
    return runs


def substrate(params: Params | None = None, *, radius=REFERENCE_RADIUS, density=REFERENCE_DENSITY,
              ratio=50.0, wall=False, velocities=None, n=24, vmin=1e-6, vmax=2.0, engine="lammps",
              dt=None, steps_per_tc=None, progress=False, exact_points=300) -> dict:
    """A grain hitting a large frozen grain (cold spray): deposition vs impact velocity.

    ``params`` defaults to the reference set with jump-in adhesion fa = 5e-7 N
    (the paper's Fig. 5 material). The substrate grain has ``ratio`` times the
    radius and is frozen (mr = m1, a12 = 2 a ratio/(1 + ratio)); with ``wall=True``
    it is a plane wall instead (``ratio`` unused; mr = m1, a12 = 2 a, docs/model.md
    sec. 11).

    Two sticking regimes are expected: adhesion sticking below about
    v_f^a = fa/sqrt(mr kca) (eq. 20; the grain leaves contact too slowly to
    escape the non-contact range) and the plastic window chi_c1 <= chi <=
    chi_c2 (eqs. 31, 35) at high speed.

    Returns
    -------
    dict
        ``velocity``, ``e``, ``stuck``, ``chi`` (engine points); ``exact``
        (dense line: ``velocity``, ``e``, ``stuck``); ``v_fa`` (eq. 20),
        ``v_window`` (v at chi_c1, chi_c2), ``regimes`` (sticking intervals
        of the engine points), ``regimes_exact``, ``grains``, ``params``.
    """
    if params is None:
        params = Params.reference(adhesion="jumpin", fa=5e-7)
    g = Grains(radius, density, wall=True) if wall else \
        Grains(radius, density, radius2=ratio * radius, frozen=True)
    if velocities is None:
        velocities = _substrate_velocities(params, g, n, vmin, vmax)
    velocities = np.sort(np.asarray(velocities, dtype=float))
    if steps_per_tc is None and dt is None:
        steps_per_tc = ADHESIVE_STEPS_PER_TC if params.adhesion != "none" else None
    s = restitution_sweep(params, g, velocity=velocities, engine=engine, dt=dt,
                          steps_per_tc=steps_per_tc, progress=progress,
                          desc=f"substrate impacts ({engine})")
    vline = np.unique(np.concatenate([np.geomspace(vmin, vmax, exact_points), velocities]))
    ex = exact_sweep(params, g, velocity=vline)
    v_fa = params.v_f_a(g.mr)
    v_win = (np.nan, np.nan)
    if not params.elastic:
        c1, c2 = theory.sticking_window(params.eta, params.beta, params.unloading)
        vp = params.v_p(g.mr, g.a12)
        v_win = (c1 * vp, c2 * vp)
    return dict(velocity=velocities, e=s["e"], e_n=s["e_n"], stuck=s["stuck"], chi=s["chi"],
                dt=s["dt"], exact=ex, v_fa=v_fa, v_window=v_win,
                regimes=sticking_intervals(velocities, s["stuck"]),
                regimes_exact=sticking_intervals(ex["velocity"], ex["stuck"]),
                grains=g, params=params, engine=engine)


def _substrate_velocities(params, g, n, vmin, vmax):
    """Log-spaced velocities plus a few inside each expected sticking regime."""
    v = list(np.geomspace(vmin, vmax, max(n - 4, 2)))
    v_fa = params.v_f_a(g.mr)
    if v_fa > vmin:
        v += [0.5 * v_fa]
    if not params.elastic:
        c1, c2 = theory.sticking_window(params.eta, params.beta, params.unloading)
        if np.isfinite(c1):
            vp = params.v_p(g.mr, g.a12)
            v += list(np.geomspace(c1 * vp, c2 * vp, 5)[1:-1])
    return np.unique(np.array(v))
