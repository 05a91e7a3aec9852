"""The rolling and twisting part of the crosscheck: ``compute pair/local p11-p14``
against the reference engine (docs/model.md sec. 12).

LAMMPS's pair/local values are ``single()`` re-evaluations at the end of a step:
the stored history (springs not advanced; the reference's ``update=False``), the
current positions, and the velocities and spins the pair style sees then.  For
an owned partner those are the full-step ``v_{n+1}``, ``omega_{n+1}``; for a
ghost partner (a pair across a periodic boundary, the second atom of the row)
they are what the last communication sent, at the start of the step's force
evaluation: the half-step ``v_{n+1/2}``, ``omega_{n+1/2}``.  The replay does the
same: one evaluation with every atom at the full step for the pairs within the
box, and for the pairs across a boundary evaluations in which their ghost atoms
are at the half step (in batches in which no ghost atom is the owned atom of
another pair of the batch).  Compared: the rolling torque on the first atom
(p11-p13; negated where that atom has the higher ID, since the reference reports
it on the lower) and the twisting torque along n (p14, the same from either atom).
"""

from __future__ import annotations

import numpy as np

from .crosscheck_walls import relative

__all__ = ["pair_local_difference", "resistance_torques"]


def resistance_torques(ev):
    """The largest rolling and twisting torques of an evaluation (empty list: none)."""
    return [float(np.max(np.abs(t), initial=0.0)) for t in (ev.roll_torque, ev.twist_torque)
            if t is not None]


def _torques(ev, base):
    """Per pair key: (rolling torque on the lower ID (3), twisting torque) of an evaluation."""
    m = len(ev.pairs)
    r = np.zeros((m, 3)) if ev.roll_torque is None else ev.roll_torque
    o = np.zeros(m) if ev.twist_torque is None else ev.twist_torque
    return ev.pairs[:, 0] * base + ev.pairs[:, 1], np.column_stack([r, o])


def _crossing(scene, x, a, b):
    """Rows whose atoms (by id) are more than half a period apart on a periodic axis."""
    d = x[a - 1] - x[b - 1]
    out = np.zeros(len(a), bool)
    for k, p in enumerate(scene.periodic):
        if p:
            out |= np.abs(d[:, k]) > 0.5 * (scene.box[k, 1] - scene.box[k, 0])
    return out


def pair_local_difference(ref, scene, rows, lkey, x, full, half, hist, springs):
    """Largest difference of pair/local's p11-p14 from the reference's replay of
    ``single()`` over the largest such torque of either engine.

    Parameters
    ----------
    ref : ReferenceEngine
    scene : Scene
    rows : ndarray (M, 10)
        LAMMPS's rows (id1 id2 delta dmax k2 branch p11 p12 p13 p14), sorted by
        the pair key ``lkey`` (lower id * base + higher id).
    x : ndarray (N, 3)
        Positions at the end of the step (atom ids 1..N in order).
    full, half : tuple of ndarray (N, 3)
        (v, omega) at the full step and at the half step.
    hist : dict
        The stored history after the step.
    springs : dict
        ``xi``, ``roll``, ``twist`` (and for walls ``step``, ``wall_history``)
        keywords of :meth:`ReferenceEngine.evaluate`.
    """
    base = int(scene.ids.max()) + 1
    a, b = rows[:, 0].astype(np.int64), rows[:, 1].astype(np.int64)
    want = np.zeros((len(rows), 4))
    keys, vals = _torques(ref.evaluate(x, full[0], hist, update=False, omega=full[1],
                                       **springs), base)
    pos = np.searchsorted(keys, lkey)
    ok = (pos < len(keys)) & (keys[np.minimum(pos, len(keys) - 1)] == lkey)
    cross = _crossing(scene, x, a, b) & ok
    want[ok & ~cross] = vals[pos[ok & ~cross]]
    todo = list(np.flatnonzero(cross))
    while todo:
        ghosts, owned, batch, rest = set(), set(), [], []
        for r in todo:
            i, j = int(a[r]), int(b[r])
            if i in ghosts or j in owned:
                rest.append(r)
                continue
            ghosts.add(j)
            owned.add(i)
            batch.append(r)
        g = np.array(sorted(ghosts)) - 1
        v, w = full[0].copy(), full[1].copy()
        v[g], w[g] = half[0][g], half[1][g]
        keys, vals = _torques(ref.evaluate(x, v, hist, update=False, omega=w, **springs), base)
        bt = np.array(batch)
        want[bt] = vals[np.searchsorted(keys, lkey[bt])]
        todo = rest
    # p11-p13 are on LAMMPS's first atom: the negative of the reference's where that
    # atom has the higher ID; p14 is the same from either atom
    sign = np.where(a < b, 1.0, -1.0)
    got = np.column_stack([sign[:, None] * rows[:, 6:9], rows[:, 9]])
    diff = float(np.max(np.abs(got - want), initial=0.0))
    scale = max(float(np.max(np.abs(got), initial=0.0)), float(np.max(np.abs(want), initial=0.0)))
    return relative(diff, scale)
