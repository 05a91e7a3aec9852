"""The result of one force evaluation of the reference engine
(:meth:`mesocontact.engines.reference.ReferenceEngine.evaluate`)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .walls import WallContacts

__all__ = ["Evaluation"]


class Evaluation(NamedTuple):
    """Result of :meth:`ReferenceEngine.evaluate` (one force evaluation).

    Attributes
    ----------
    forces : ndarray (N, dim)
        Total force on each atom as the integrator sees it (pair forces, plus
        gravity, with frozen atoms zeroed), force.
    history_new : dict
        ``{(id_i, id_j): (dmax, touched)}`` after the evaluation (a copy of the
        given history if ``update`` is False). Only non-zero entries.
    pe : float
        Potential energy, the sum of the law energies (docs/model.md sec. 7).
    pairs : ndarray (M, 2) of int
        Atom IDs (id_i < id_j) of the pairs within their interaction range
        (``delta > delta_a``; ``delta > 0`` without adhesion), sorted by ID.
    delta, f, dmax : ndarray (M,)
        Overlap, normal force (repulsive > 0; on atom id_i along ``n`` from
        id_j to id_i) and history overlap after the evaluation (as written,
        i.e. unchanged if ``update`` is False).
    branch : ndarray (M,) of int8
        0 none, 1 loading, 2 un/reloading on k2, 3 tensile, 4 adhesion.
    pair_forces : ndarray (N, dim)
        Pair forces only (no gravity, no freeze).
    index : ndarray (M, 2) of int
        Atom indices (rows of x) of ``pairs``.
    touched : ndarray (M,) of int8
        Jump-in flag after the evaluation (0 unless adhesion is jumpin).
    energy, k2 : ndarray (M,)
        Law energy and un/reloading stiffness of each pair (the energy
        includes ``0.5 kt |xi|^2`` with friction).
    torques : ndarray (N, 3) or None
        With friction (of pairs or walls): total torque on each atom as the
        integrator sees it (frozen atoms zeroed); None without friction.
    pair_torques : ndarray (N, 3) or None
        With friction: torques from the pairs only (no freeze).
    ft : ndarray (M, 3) or None
        With friction: tangential force on atom id_i (0 for pairs apart).
    xi : ndarray (M, 3) or None
        With friction: tangential spring of each pair after the evaluation, in
        the orientation of id_i (the input, unchanged, if ``update`` is False).
    slip : ndarray (M,) of bool or None
        With friction: the pair slides (Coulomb limit reached).
    xi_new : dict or None
        With friction: ``{(id_i, id_j): xi}`` of all non-zero springs after
        the evaluation (the given ones, re-oriented, if ``update`` is False).
    roll_torque : ndarray (M, 3) or None
        With rolling resistance: the rolling torque ``a' n x f_r`` on atom
        id_i (LAMMPS ``compute pair/local p11 p12 p13`` seen from id_i).
    twist_torque : ndarray (M,) or None
        With twisting resistance: ``a' f_o``, the twisting torque on id_i
        along n (``p14``; the same seen from id_j).
    roll_slip, twist_slip : ndarray (M,) of bool or None
        ``f_r`` (``f_o``) sits on its limit.
    xi_r, xi_o : ndarray (M, 3), (M,) or None
        The rolling and twisting springs after the evaluation.
    roll_new, twist_new : dict or None
        ``{(id_i, id_j): xi_r}`` and ``{(id_i, id_j): xi_o}`` of the non-zero
        springs after the evaluation (the given ones if ``update`` is False).
    walls : WallContacts or None
        With walls: each grain's contact with each wall (the fix's
        ``contacts`` array), the force on each wall (its global vector), the
        wall energies and the wall history after the evaluation. ``forces``,
        ``torques`` and ``pe`` include the walls; ``pair_forces`` and
        ``pair_torques`` do not.
    """

    forces: np.ndarray
    history_new: dict
    pe: float
    pairs: np.ndarray
    delta: np.ndarray
    f: np.ndarray
    dmax: np.ndarray
    branch: np.ndarray
    pair_forces: np.ndarray
    index: np.ndarray
    touched: np.ndarray
    energy: np.ndarray
    k2: np.ndarray
    torques: np.ndarray | None = None
    pair_torques: np.ndarray | None = None
    ft: np.ndarray | None = None
    xi: np.ndarray | None = None
    slip: np.ndarray | None = None
    xi_new: dict | None = None
    walls: WallContacts | None = None
    roll_torque: np.ndarray | None = None
    twist_torque: np.ndarray | None = None
    roll_slip: np.ndarray | None = None
    twist_slip: np.ndarray | None = None
    xi_r: np.ndarray | None = None
    xi_o: np.ndarray | None = None
    roll_new: dict | None = None
    twist_new: dict | None = None
