"""Friction of grain pairs in the reference engine: tangential springs, and with them
rolling and twisting resistance (docs/model.md secs. 10, 12).

The order of operations is that of ``PairGranLuding::interact``
(lammps_src/pair_gran_luding.cpp) for the pairs in contact (``delta > 0``),
all at once: the slip velocity, :func:`mesocontact.law.tangential_force`
(force ``f_t`` on i, ``-f_t`` on j, torques ``-a_i n x f_t`` and ``-a_j n x
f_t``), then, if some type pair has them, :func:`mesocontact.law.resistance_torques`
with the arm ``a' = a12 / 2`` and ``w = w_i - w_j`` (torque ``T`` on i, ``-T``
on j, no force).  The springs of a pair are the columns of one array laid out by
:class:`~mesocontact.engines.neighbours.SpringLayout`; pairs apart (held by
adhesion beyond contact) and type pairs without a spring keep none.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import law
from ._arrays import cross_rows

__all__ = ["PairFriction", "friction_forces"]


class PairFriction(NamedTuple):
    """Friction part of one force evaluation, per candidate pair (M) or atom (N)."""

    torque: np.ndarray            # (N, 3) pair torques on the atoms
    springs: np.ndarray           # (M, width) springs as written (unchanged if not update)
    ft: np.ndarray                # (M, 3) tangential force on atom i
    slip: np.ndarray              # (M,) bool: f_t on the Coulomb limit
    roll_torque: np.ndarray | None = None    # (M, 3) a' n x f_r on atom i
    roll_slip: np.ndarray | None = None      # (M,) bool: f_r on its limit
    twist_torque: np.ndarray | None = None   # (M,) a' f_o, the twisting torque on i along n
    twist_slip: np.ndarray | None = None     # (M,) bool: f_o on its limit


def _scatter(rows_i, rows_j, ic, jc, n_atoms):
    """(N, 3) sums of rows_i on atoms ic and rows_j on atoms jc."""
    slots = (3 * np.concatenate([ic, jc])[:, None] + np.arange(3)).ravel()
    return np.bincount(slots, np.concatenate([rows_i, rows_j]).ravel(),
                       3 * n_atoms).reshape(n_atoms, 3)


def _at(coeffs, c):
    """Coefficients of the contacts c (scalars stay scalars)."""
    return type(coeffs)(*(a if np.ndim(a) == 0 else a[c] for a in coeffs))


def empty(n_atoms, layout, roll, twist):
    """What :func:`friction_forces` gives for no candidate pairs."""
    return PairFriction(np.zeros((n_atoms, 3)), np.zeros((0, layout.width)), np.zeros((0, 3)),
                        np.zeros(0, bool),
                        np.zeros((0, 3)) if roll else None, np.zeros(0, bool) if roll else None,
                        np.zeros(0) if twist else None, np.zeros(0, bool) if twist else None)


def friction_forces(radius, dt, layout, springs, omega, cand_i, cand_j, a12, v, dx, r, delta,
                    load, hx, update, F, en):
    """Tangential, rolling and twisting terms of the contacts (adds to F and en in place).

    Parameters
    ----------
    radius : ndarray (N,)
    dt : float
        Time step (the springs advance by their velocity times dt).
    layout : SpringLayout
    springs : PairSprings
        Per-pair coefficients (rows of type pairs without a spring are zeros).
    omega : ndarray (N, 3) or None
        Angular velocities (None: at rest).
    cand_i, cand_j : ndarray (M,)
        Atom indices of the candidate pairs (i: the lower ID).
    a12 : ndarray (M,)
        Reduced radii of the pairs.
    v : ndarray (N, 3)
        Velocities.
    dx : sequence of 3 ndarray (M,)
        ``x_i - x_j`` (minimum image); ``r`` its length; ``delta`` the overlap.
    load : ndarray (M,)
        The Coulomb load of the normal law.
    hx : ndarray (M, width) or None
        Springs before the evaluation (None: none).
    update : bool
        Real step (springs advanced and written) or setup (kept).
    F : ndarray (N, 3)
        Pair forces, to which the tangential forces are added.
    en : ndarray (M,)
        Pair energies; the spring energies are added.

    Returns
    -------
    PairFriction, en
    """
    n_atoms, m = len(radius), len(delta)
    c = np.flatnonzero(delta > 0.0)
    ic, jc = cand_i[c], cand_j[c]
    rc = r.take(c)
    nrm = np.stack([dx[k].take(c) / rc for k in range(3)], axis=1)  # from j to i
    # (take: rows gathered ~5x faster than by fancy indexing)
    vr = v.take(ic, axis=0) - v.take(jc, axis=0)
    ai, aj = radius.take(ic), radius.take(jc)
    w = omega if omega is not None else np.zeros((n_atoms, 3))
    wi, wj = w.take(ic, axis=0), w.take(jc, axis=0)
    wr = ai[:, None] * wi + aj[:, None] * wj
    # velocity of i relative to j at the contact point (i's at -a_i n, j's at +a_j n),
    # tangential part: v_r - (v_r.n) n + n x (a_i w_i + a_j w_j)
    vt = vr - np.einsum("ij,ij->i", vr, nrm)[:, None] * nrm + cross_rows(nrm, wr)
    tc = _at(springs.tang, c)
    old = hx.take(c, axis=0) if hx is not None and len(hx) else np.zeros((len(c), layout.width))
    res = law.tangential_force(tc, nrm, vt, old[:, 0:3], load[c], dt, update)
    ft = np.zeros((m, 3))
    ft[c] = res.force
    slip = np.zeros(m, bool)
    slip[c] = res.slip
    new = np.zeros((len(c), layout.width))      # the springs of the contacts after the call
    new[:, 0:3] = res.xi
    en = en + np.bincount(c, res.energy, m) if len(c) else en
    tor = cross_rows(nrm, res.force)                                     # n x f_t
    # f_t on i, -f_t on j; torques -a_i n x f_t on i, -a_j n x f_t on j
    F += _scatter(res.force, -res.force, ic, jc, n_atoms)
    T = -_scatter(ai[:, None] * tor, aj[:, None] * tor, ic, jc, n_atoms)
    out = dict(torque=T, ft=ft, slip=slip)
    # per spring: its columns and the contacts' stiffness (0: the type pair has none)
    unset = [(slice(0, 3), tc.kt)]
    if springs.roll is not None or springs.twist is not None:
        rc_, oc_ = (None if s is None else _at(s, c) for s in (springs.roll, springs.twist))
        rt = law.resistance_torques(
            rc_, oc_, nrm, wi - wj, 0.5 * a12[c],
            old[:, layout.roll] if rc_ is not None else None,
            old[:, layout.twist] if oc_ is not None else None, load[c], dt, update)
        T += _scatter(rt.torque, -rt.torque, ic, jc, n_atoms)       # T on i, -T on j
        en = en + np.bincount(c, rt.energy, m) if len(c) else en
        if rc_ is not None:
            new[:, layout.roll] = rt.rolling.xi
            out["roll_torque"] = np.zeros((m, 3))
            out["roll_torque"][c] = rt.rolling_torque
            out["roll_slip"] = np.zeros(m, bool)
            out["roll_slip"][c] = rt.rolling.slip
            unset.append((layout.roll, rc_.kr))
        if oc_ is not None:
            new[:, layout.twist] = rt.twisting.xi
            out["twist_torque"] = np.zeros(m)
            out["twist_torque"][c] = rt.twisting_torque
            out["twist_slip"] = np.zeros(m, bool)
            out["twist_slip"][c] = rt.twisting.slip
            unset.append((layout.twist, oc_.ko))
    if update:
        # type pairs without a spring keep none (as LAMMPS stores 0 for them)
        for col, k in unset:
            if np.ndim(k):
                new[k == 0.0, col] = 0.0
        written = np.zeros((m, layout.width))   # apart (also held by adhesion): springs gone
        written[c] = new
    else:
        written = np.zeros((m, layout.width)) if hx is None else hx.copy()
    return PairFriction(springs=written, **out), en
