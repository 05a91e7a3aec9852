"""Neighbour lists of the reference engine: candidate pairs, and their history by pair key.

Like LAMMPS ``neighbor skin bin``: :func:`find_pairs` finds the pairs closer
than ``a_i + a_j + margin`` with :class:`scipy.spatial.cKDTree` (grains grouped
in radius classes a factor 2 wide, so that a huge grain, e.g. a frozen
substrate, does not inflate everybody's search radius; minimum image on the
periodic axes).

A pair is keyed ``id_i * key_base + id_j`` (id_i < id_j, ``key_base`` = largest
atom ID + 1). Its history (``dmax`` and the jump-in flag ``touched``; with
friction the springs: the tangential ``xi``, seen from id_i, and with rolling
and twisting resistance ``xi_r`` and ``xi_o``, the same from either grain, as
the columns of one array laid out by :class:`SpringLayout`) lives in arrays
aligned with a list sorted by key and is carried to a new list with
:func:`numpy.searchsorted` (:func:`history_to`, :func:`xi_to`); the dicts
``{(id_i, id_j): ...}`` that users see are views (:func:`history_view`,
:meth:`SpringLayout.views`) and inputs (:func:`history_arrays`,
:meth:`SpringLayout.arrays`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["periodic_box", "find_pairs", "min_image", "history_to", "xi_to", "history_arrays",
           "history_view", "xi_view", "SpringLayout"]


def periodic_box(box, dim):
    """``(lo, length)`` per axis from the engine's ``box`` argument (length 0: not periodic).

    ``box``: None (nothing periodic) or, per axis, None, a length L (periodic
    on [0, L)) or a pair (lo, hi).
    """
    lo_ = np.zeros(dim)
    len_ = np.zeros(dim)
    if box is not None:
        box = list(box)
        if len(box) != dim:
            raise ValueError(f"box: {len(box)} axes given, expected {dim}")
        for k, b in enumerate(box):
            if b is None:
                continue
            if np.ndim(b) == 0:
                lo, hi = 0.0, float(b)
            else:
                lo, hi = (float(t) for t in b)
            if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
                raise ValueError(f"box axis {k}: ({lo}, {hi}) needs finite hi > lo")
            lo_[k], len_[k] = lo, hi - lo
    return lo_, len_


def find_pairs(x, radius, margin, box_lo, box_len):
    """Atom index pairs (i, j) with |r_i - r_j| < a_i + a_j + margin.

    ``box_lo``, ``box_len``: the periodic box, per axis (``box_len`` 0 on the
    axes that do not wrap).
    """
    r = radius
    periodic = box_len > 0.0
    pax = np.flatnonzero(periodic)
    xt = x.copy()
    boxsize = None
    if pax.size:
        p = pax
        xt[:, p] = np.mod(xt[:, p] - box_lo[p], box_len[p])
        xt[:, p] = np.where(xt[:, p] >= box_len[p], 0.0, xt[:, p])
        # non-periodic axes of a mixed box: a period longer than the extent
        # plus twice the largest search radius, so no pair is found through it
        # (documented cKDTree behaviour only; no reliance on boxsize = 0)
        boxsize = box_len.copy()
        reach = 2.0 * (2.0 * r.max() + margin)
        for k in np.flatnonzero(~periodic):
            lo = xt[:, k].min()
            xt[:, k] -= lo
            boxsize[k] = xt[:, k].max() * (1 + 1e-12) + reach
    cls = np.floor(np.log2(r / r.min())).astype(np.int64)
    classes = np.unique(cls)
    members = [np.flatnonzero(cls == c) for c in classes]
    rmax = [r[m].max() for m in members]
    trees = [cKDTree(xt[m], boxsize=boxsize) for m in members]
    ii, jj = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for a in range(len(classes)):
        for b in range(a, len(classes)):
            cut = rmax[a] + rmax[b] + margin
            if a == b:
                pr = trees[a].query_pairs(cut, output_type="ndarray")
                ii.append(members[a][pr[:, 0]])
                jj.append(members[a][pr[:, 1]])
            else:
                sd = trees[a].sparse_distance_matrix(trees[b], cut, output_type="ndarray")
                ii.append(members[a][sd["i"]])
                jj.append(members[b][sd["j"]])
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    dx = min_image(x[i] - x[j], box_len)
    rr = np.sqrt(np.einsum("ij,ij->i", dx, dx))
    keep = rr < r[i] + r[j] + margin
    return i[keep], j[keep]


def min_image(dx, box_len):
    """Minimum-image differences (in place) on the axes with ``box_len`` > 0."""
    p = np.flatnonzero(box_len > 0.0)
    if p.size:
        dx[:, p] -= box_len[p] * np.rint(dx[:, p] / box_len[p])
    return dx


def history_to(cand_key, keys, dmax, touched):
    """History arrays (dmax, touched) aligned with the list keys ``cand_key`` (sorted), from
    sorted (keys, dmax, touched)."""
    hd = np.zeros(len(cand_key))
    ht = np.zeros(len(cand_key), np.int8)
    if len(keys) and len(cand_key):
        pos = np.searchsorted(cand_key, keys)
        pos_c = np.minimum(pos, len(cand_key) - 1)
        ok = cand_key[pos_c] == keys
        hd[pos_c[ok]] = dmax[ok]
        ht[pos_c[ok]] = touched[ok]
    return hd, ht


def xi_to(cand_key, keys, xi):
    """Spring array (M, width) aligned with the list keys ``cand_key`` (sorted), from sorted
    (keys, xi (K, width))."""
    hx = np.zeros((len(cand_key),) + np.shape(xi)[1:])
    if len(keys) and len(cand_key):
        pos = np.minimum(np.searchsorted(cand_key, keys), len(cand_key) - 1)
        ok = cand_key[pos] == keys
        hx[pos[ok]] = xi[ok]
    return hx


def history_arrays(hist, key_base):
    """Sorted (keys, dmax, touched) arrays from a history dict."""
    items = list((hist or {}).items())
    keys = np.zeros(len(items), np.int64)
    hd = np.zeros(len(items))
    ht = np.zeros(len(items), np.int8)
    for n, ((a, b), val) in enumerate(items):
        a, b = int(min(a, b)), int(max(a, b))
        d, t = (val, 0) if np.ndim(val) == 0 else (val[0], val[1] if len(val) > 1 else 0)
        if not (0 < a and b < key_base):
            raise ValueError(f"history: pair ({a}, {b}) has an unknown atom ID")
        keys[n], hd[n], ht[n] = a * key_base + b, float(d), int(t)
    order = np.argsort(keys, kind="stable")
    return keys[order], hd[order], ht[order]


def history_view(keys, hd, ht, key_base):
    """``{(id_i, id_j): (dmax, touched)}`` of the non-zero histories."""
    return {(int(k // key_base), int(k % key_base)): (float(d), int(t))
            for k, d, t in zip(keys, hd, ht) if d != 0.0 or t != 0}


def xi_view(keys, xi, key_base):
    """``{(id_i, id_j): xi}`` of the non-zero springs."""
    nz = np.any(xi != 0.0, axis=1)
    return {(int(k // key_base), int(k % key_base)): xi[m].copy()
            for m, k in zip(np.flatnonzero(nz), keys[nz])}


class SpringLayout(NamedTuple):
    """Columns of a pair's springs: ``xi`` 0:3 (seen from the lower ID), then with
    rolling resistance ``xi_r`` (3), with twisting ``xi_o`` (1), as LAMMPS's
    history slots (docs/model.md sec. 3.1)."""

    roll: slice | None
    twist: int | None
    width: int

    @classmethod
    def of(cls, rolling, twisting):
        roll = slice(3, 6) if rolling else None
        twist = (6 if rolling else 3) if twisting else None
        return cls(roll, twist, 3 + 3 * bool(rolling) + bool(twisting))

    def arrays(self, key_base, xi=None, roll=None, twist=None):
        """Sorted (keys, springs (K, width)) from ``{(a, b): xi seen from a}`` (negated
        if a > b), ``{(a, b): xi_r}`` and ``{(a, b): xi_o}`` (either order: the same
        from both grains)."""
        rows = {}

        def row(a, b, what):
            a, b = int(a), int(b)
            lo, hi = min(a, b), max(a, b)
            if not (0 < lo and hi < key_base) or a == b:
                raise ValueError(f"{what} history: pair ({a}, {b}) has an unknown atom ID")
            return rows.setdefault(lo * key_base + hi, np.zeros(self.width)), a < b

        for (a, b), val in (xi or {}).items():
            r, up = row(a, b, "tangential")
            w = np.array(val, dtype=float).reshape(3)
            r[0:3] = w if up else -w
        for what, given, col in (("rolling", roll, self.roll), ("twisting", twist, self.twist)):
            if given and col is None:
                raise ValueError(f"{what} history given, but no type pair has {what} "
                                 "resistance")
            for (a, b), val in (given or {}).items():
                r, _ = row(a, b, what)
                r[col] = np.array(val, dtype=float).reshape(-1 if what == "rolling" else ())
        keys = np.array(sorted(rows), dtype=np.int64)
        vals = np.array([rows[k] for k in keys.tolist()]).reshape(len(keys), self.width)
        return keys, vals

    def views(self, keys, hx, key_base):
        """``(xi, xi_r, xi_o)`` dicts ``{(id_i, id_j): ...}`` of the non-zero springs
        (None for a spring the layout lacks)."""
        tw = None
        if self.twist is not None:
            col = hx[:, self.twist]
            tw = {(int(k // key_base), int(k % key_base)): float(col[m])
                  for m, k in zip(np.flatnonzero(col != 0.0), keys[col != 0.0])}
        return (xi_view(keys, hx[:, 0:3], key_base),
                None if self.roll is None else xi_view(keys, hx[:, self.roll], key_base), tw)
