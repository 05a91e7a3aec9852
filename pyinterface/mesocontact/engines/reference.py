"""A NumPy reference engine that replicates LAMMPS step by step.

The engine integrates N spheres interacting through the contact law of
:mod:`mesocontact.law` (``pair_style gran/luding``) exactly as LAMMPS does with
``fix nve/sphere`` (docs/model.md sec. 8), so that the pair style can be checked
against it trajectory by trajectory:

* velocity Verlet: ``v += dt/2 F/m; x += dt v``; forces at
  ``(x_{n+1}, v_{n+1/2})`` (the damping sees the half-step velocity);
  ``v += dt/2 F/m``;
* ``run(n)`` is LAMMPS ``run n``: first a *setup* force evaluation at the
  current state in which the contact history is not written at all, then n
  steps whose force evaluations update the history (sec. 3);
* contact history (``dmax``, jump-in ``touched``) is keyed by the atom-ID pair
  (min id, max id) and dropped when the pair leaves its interaction range
  (``delta <= 0``, or ``delta <= delta_a`` for jump-in), in real steps only;
* after the pair forces, plane walls (``fix wall/gran/luding``,
  :mod:`mesocontact.engines.walls`), then ``fix gravity`` (``m g`` added each
  evaluation), then ``fix freeze`` (force of frozen atoms zeroed; they never move);
* orthogonal periodic boxes (any subset of axes), minimum image.

Units are any consistent set (SI in the examples).

Rotation and friction (``Params(kt=..., mu=..., gamma_t=...)``, LAMMPS
``pair_coeff ... tangential kt mu gamma_t``; 3-d only): the angular velocities
``omega`` are integrated exactly like ``fix nve/sphere`` (solid spheres,
``omega += dt/2 T / (0.4 m a^2)`` in both half steps); the tangential force of
:func:`mesocontact.law.tangential_force` acts at the contact point with torques
``T_i -= a_i n x f_t``, ``T_j -= a_j n x f_t``; ``fix freeze`` zeroes the
torque of frozen atoms too, so their omega stays 0. Without friction nothing of
this is computed (omega stays as given, torques are 0).  With rolling and
twisting resistance (``Params(kr=..., ko=...)``, docs/model.md sec. 12) the
pairs in contact also get the torques of :func:`mesocontact.law.resistance_torques`
(``T`` on the lower-ID atom i, ``-T`` on j, no force); their springs ``xi_r``
and ``xi_o`` are the same seen from either grain (LAMMPS copies them when a
pair changes owner), so their dicts need no orientation.  The friction terms
are :mod:`mesocontact.engines.pair_friction`.

The tangential spring ``xi`` of a pair is stored with the pair key
(id_i < id_j) **in the orientation of the lower-ID atom i**: the tangential
force on atom i is ``-(kt xi + gamma_t v_t)`` with ``v_t`` the velocity of i
relative to j at the contact point. LAMMPS stores it in the orientation of
whichever atom owns the pair in its neighbour list (and negates it when the
pair changes owner, ``transfer_history``), i.e. as ``-xi`` when that is the
higher-ID atom. Everywhere in this module a dict ``{(a, b): xi}`` means "the
spring seen from atom a": keys with a > b are negated on input, and outputs
always use (lower, higher) keys.

Neighbour lists (like LAMMPS ``neighbor skin bin``): candidate pairs within
``a_i + a_j + |delta_a|max + skin`` are found with :class:`scipy.spatial.cKDTree`
(grains are grouped in radius classes a factor 2 wide so that a huge grain, e.g.
a frozen substrate, does not inflate everybody's search radius) and re-used
until some atom has moved more than ``skin / 2``. Positions are wrapped back
into periodic boxes only when the list is rebuilt (in ``setup()`` and when the
displacement criterion triggers), as LAMMPS does on re-neighbouring; compare
trajectories through :attr:`ReferenceEngine.unwrapped_x` or minimum-image
differences. The history lives in arrays aligned with the candidate list
(sorted by the pair key ``id_i (maxid + 1) + id_j``) and is carried to a new
list with :func:`numpy.searchsorted`; the ``dict`` form is only a view
(:mod:`mesocontact.engines.neighbours`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import law
from ..timestep import check_time_step, grain_contacts
from . import pair_friction
from ._arrays import check_array
from .neighbours import (SpringLayout, find_pairs, history_arrays, history_to, history_view,
                         periodic_box, xi_to)
from .evaluation import Evaluation
from .type_tables import PairSprings, pair_groups, type_tables
from .walls import WallHistory, WallSet

__all__ = ["Evaluation", "ReferenceEngine"]


class _Candidates(NamedTuple):
    """A neighbour list: candidate pairs sorted by key, with static per-pair data."""

    i: np.ndarray        # atom index with the smaller ID
    j: np.ndarray        # atom index with the larger ID
    key: np.ndarray      # id_i * (maxid + 1) + id_j, sorted ascending
    radsum: np.ndarray   # a_i + a_j
    a12: np.ndarray      # 2 a_i a_j / (a_i + a_j)
    da: np.ndarray       # delta_a of the pair's type pair (0 without adhesion)
    groups: tuple        # of type_tables.Group
    springs: PairSprings | None = None   # friction (and resistance) coefficients; None: off


class ReferenceEngine:
    """N spheres with the gran/luding contact law, integrated like LAMMPS.

    Parameters
    ----------
    x, v : array_like (N, dim)
        Positions and velocities (dim = 2 or 3), distance and distance/time.
    radius : array_like (N,)
        Radii (> 0), distance.
    mass : array_like (N,)
        Masses (LAMMPS rmass), mass. Must be finite and > 0 for mobile atoms;
        frozen atoms may have any positive mass, even ``inf``.
    params : Params or dict
        One parameter set for all pairs, or ``{(ti, tj): Params}`` per type
        pair; unset ``ti != tj`` pairs are mixed from ``(ti, ti)`` and
        ``(tj, tj)`` by :meth:`Params.mixed` (docs/model.md sec. 2.2).
    dt : float
        Time step, time.
    ids : array_like of int (N,), optional
        Atom IDs (>= 1, unique); default 1..N.
    types : array_like of int (N,), optional
        Atom types; default all 1.
    box : sequence, optional
        Periodicity per axis: None (non-periodic), a length L (periodic on
        [0, L)) or a pair (lo, hi). ``None`` for a fully non-periodic system.
        Periodic lengths must exceed twice the largest neighbour cutoff.
    frozen : array_like of bool (N,), optional
        Atoms held fixed (``fix freeze``): their velocity is set to zero and
        their force is zeroed after each evaluation (after gravity).
    gravity : array_like (dim,), optional
        Acceleration g; ``m g`` is added to every mobile atom (``fix gravity``).
    skin : float, optional
        Neighbour skin (performance only); default 0.2 * median radius.
    omega : array_like (N, 3), optional
        Initial angular velocities (1/time); default 0. Only integrated when
        some type pair or wall has friction (then dim must be 3); frozen
        atoms get 0.
    walls : sequence of PlaneWall, optional
        Plane walls (``fix wall/gran/luding``, :mod:`mesocontact.engines.walls`)
        acting on every atom, in this order, after the pair forces and before
        gravity and freeze (the LAMMPS input must define the fixes in that
        order); their energy joins ``pe`` (``fix_modify ID energy yes``).
        A moving wall is placed by the step number :attr:`ntimestep`.
        A grain behind a wall feels nothing from it; each run (and each
        :meth:`evaluate`) that finds such grains warns once
        (:class:`~mesocontact.engines.walls.WallSideWarning`).

    Attributes
    ----------
    x, v, f : ndarray (N, dim)
        Current positions (wrapped at re-neighbouring), velocities, forces.
    ntimestep : int
        Number of steps taken. ``time`` is the elapsed time.
    ke, pe : float
        Translational kinetic energy and potential energy (sum of the law
        energies of the last force evaluation).
    omega, torque : ndarray (N, 3)
        Angular velocities and torques (as the integrator sees them); with
        friction only (``ke_rot`` is the rotational kinetic energy).
    wall_forces : ndarray (nw, dim)
        Force the grains exert on each wall in the last evaluation (the
        fix's global vector); ``wall_history`` the per-grain wall history.
    """

    def __init__(self, x, v, radius, mass, params, dt, *, ids=None, types=None,
                 box=None, frozen=None, gravity=None, skin=None, omega=None, walls=None):
        self.x = check_array("x", x)
        if self.x.ndim != 2 or self.x.shape[1] not in (2, 3):
            raise ValueError(f"x: shape {self.x.shape}, expected (N, 2) or (N, 3)")
        n, dim = self.x.shape
        self.v = check_array("v", v, (n, dim))
        self.radius = check_array("radius", radius, (n,), positive=True)
        self.frozen = np.zeros(n, bool) if frozen is None else np.array(frozen, bool)
        if self.frozen.shape != (n,):
            raise ValueError(f"frozen: shape {self.frozen.shape} expected ({n},)")
        self.mass = np.array(mass, dtype=float)
        if self.mass.shape != (n,):
            raise ValueError(f"mass: shape {self.mass.shape} expected ({n},)")
        mob = ~self.frozen
        if not (np.all(np.isfinite(self.mass[mob])) and np.all(self.mass[mob] > 0.0)
                and np.all(self.mass > 0.0)):
            raise ValueError("mass: must be > 0 (and finite for atoms that are not frozen)")
        self.ids = np.arange(1, n + 1, dtype=np.int64) if ids is None else \
            np.array(ids, dtype=np.int64)
        if self.ids.shape != (n,) or np.any(self.ids < 1) or len(np.unique(self.ids)) != n:
            raise ValueError("ids: must be N unique integers >= 1")
        self.types = np.ones(n, np.int64) if types is None else np.array(types, np.int64)
        if self.types.shape != (n,):
            raise ValueError(f"types: shape {self.types.shape} expected ({n},)")
        self.gravity = None if gravity is None else check_array("gravity", gravity, (dim,))
        self._setup_box(box, dim)
        self._setup_types(params)
        self.skin = 0.2 * float(np.median(self.radius)) if skin is None else float(skin)
        if not self.skin >= 0.0:
            raise ValueError(f"skin ({skin!r}) must be >= 0")
        self._margin = self._da_max + self.skin
        self._check_box()
        if self._friction and dim != 3:
            raise ValueError("friction (kt, mu, gamma_t) needs 3-d positions: rotation is 3-d")
        # no walls: none of the wall code runs
        self._walls = WallSet(walls, n, dim, self._periodic) if walls else None
        self._wall_hist = self._walls.empty_history() if self._walls else None
        self._behind_warned = False     # grains behind a wall: warned in this run
        self.wall_forces = np.zeros((len(self._walls) if self._walls else 0, dim))
        self._rotate = self._friction or bool(self._walls and self._walls.friction)
        self.omega = np.zeros((n, 3)) if omega is None else check_array("omega", omega, (n, 3))
        self.omega[self.frozen] = 0.0
        self.torque = np.zeros((n, 3))

        self.v[self.frozen] = 0.0
        self.f = np.zeros((n, dim))
        self._pair_f = np.zeros((n, dim))
        self._inv_m = np.zeros(n)
        self._inv_m[mob] = 1.0 / self.mass[mob]   # 0 for frozen atoms: they never move
        # what the time step is checked for (docs/model.md sec. 14.4), as in LAMMPS
        self._contacts = grain_contacts(self.pair_params, self.types, self.mass, self.frozen,
                                        [w.params for w in walls or ()])
        self.dt = dt
        self.image = np.zeros((n, dim), np.int64)
        self._key_base = int(self.ids.max()) + 1
        self.ntimestep = 0
        self.time = 0.0
        self.pe = 0.0
        self.ncontacts = 0          # pairs within interaction range, last evaluation
        self.nevaluations = 0       # cumulative in-range pair evaluations (steps + setups)
        self.nreneighbor = 0
        self._cand = None
        self._hd = np.zeros(0)
        self._ht = np.zeros(0, np.int8)
        self._pending = None        # history set before any neighbour list exists
        # springs (SpringLayout columns; xi in the id_i orientation)
        self._hx = np.zeros((0, self._layout.width)) if self._friction else None
        self._pending_xi = None     # springs set before any neighbour list exists
        self._forces_ready = False

    @property
    def dt(self):
        """Time step (may be changed between runs, like LAMMPS ``timestep``).

        Checked for the lightest grains of each type pair and each wall
        (:func:`mesocontact.timestep.check_time_step`): a ``TimestepWarning``
        above 1/20 of the shortest contact time, a ``ValueError`` at or beyond
        the stability limit of velocity Verlet."""
        return self._dt

    @dt.setter
    def dt(self, value):
        dt = float(value)
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt ({value!r}) must be > 0")
        check_time_step(dt, self._contacts, where="ReferenceEngine")
        self._dt = dt
        self._dtfm = 0.5 * dt * self._inv_m       # LAMMPS dtf / rmass
        # fix nve/sphere: dtirotate = (dtf / inertia) / (radius^2 rmass), inertia 0.4
        self._dtirot = np.zeros(len(self.radius))
        mob = ~self.frozen
        self._dtirot[mob] = (0.5 * dt / 0.4) / (self.radius[mob] * self.radius[mob]
                                                * self.mass[mob])

    # ----------------------------------------------------------- construction
    def _setup_box(self, box, dim):
        self._lo, self._len = periodic_box(box, dim)   # _len 0 on non-periodic axes
        self._periodic = self._len > 0.0
        self._pax = np.flatnonzero(self._periodic)

    def _setup_types(self, params):
        tt = type_tables(self.types, params)
        self._tt = tt
        self.pair_params = tt.pair_params
        self._tidx, self._ntypes, self._tp_da = tt.tidx, tt.ntypes, tt.tp_da
        self._da_max, self._damped, self._friction = tt.da_max, tt.damped, tt.friction
        self._layout = SpringLayout.of(tt.rolling, tt.twisting)

    def _check_box(self):
        if self._pax.size:
            rmax = np.sort(self.radius)[-2:].sum() if len(self.radius) > 1 else 2 * self.radius.max()
            cut = rmax + self._margin
            short = self._len[self._pax] <= 2.0 * cut
            if np.any(short):
                raise ValueError(
                    f"box: periodic length {self._len[self._pax][short].min():g} must exceed "
                    f"twice the largest neighbour cutoff {cut:g} (minimum image)")

    # -------------------------------------------------------- neighbour lists
    def _candidates(self, x, margin):
        i, j = find_pairs(x, self.radius, margin, self._lo, self._len)
        swap = self.ids[i] > self.ids[j]
        i, j = np.where(swap, j, i), np.where(swap, i, j)
        key = self.ids[i] * self._key_base + self.ids[j]
        order = np.argsort(key, kind="stable")
        i, j, key = i[order], j[order], key[order]
        ri, rj = self.radius[i], self.radius[j]
        tp = self._tidx[i] * self._ntypes + self._tidx[j]
        groups, springs = pair_groups(self._tt, tp)
        return _Candidates(i, j, key, ri + rj, 2.0 * ri * rj / (ri + rj),
                           self._tp_da[tp], groups, springs if self._friction else None)

    def _reneighbor(self):
        """Wrap positions into the box and rebuild the list, carrying the history."""
        if self._pax.size:
            p = self._pax
            shift = np.floor((self.x[:, p] - self._lo[p]) / self._len[p]).astype(np.int64)
            self.x[:, p] -= shift * self._len[p]
            hi = self.x[:, p] >= self._lo[p] + self._len[p]
            lo = self.x[:, p] < self._lo[p]
            self.x[:, p] -= hi * self._len[p]
            self.x[:, p] += lo * self._len[p]
            self.image[:, p] += shift + hi - lo
        if self._pending is not None:
            keys, hd, ht = self._pending
            self._pending = None
        elif self._cand is not None:
            nz = (self._hd != 0.0) | (self._ht != 0)
            keys, hd, ht = self._cand.key[nz], self._hd[nz], self._ht[nz]
        else:
            keys, hd, ht = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int8)
        if self._friction:
            if self._pending_xi is not None:
                xkeys, xv = self._pending_xi
                self._pending_xi = None
            elif self._cand is not None:
                nzx = np.any(self._hx != 0.0, axis=1)
                xkeys, xv = self._cand.key[nzx], self._hx[nzx]
            else:
                xkeys, xv = np.zeros(0, np.int64), np.zeros((0, self._layout.width))
        self._cand = self._candidates(self.x, self._margin)
        self._hd, self._ht = history_to(self._cand.key, keys, hd, ht)
        if self._friction:
            self._hx = xi_to(self._cand.key, xkeys, xv)
        self._x_build = self.x.copy()
        self.nreneighbor += 1

    def _need_reneighbor(self):
        if self._cand is None:
            return True
        d = self.x - self._x_build
        return np.max(np.einsum("ij,ij->i", d, d), initial=0.0) > 0.25 * self.skin ** 2

    # ------------------------------------------------------------- the forces
    def _compute(self, x, v, cand, hd, ht, update, omega=None, hx=None, want_branch=True):
        """Law on every candidate pair; pair forces on atoms; per-pair results.

        With friction (``cand.springs``) the 9th result is a
        :class:`~mesocontact.engines.pair_friction.PairFriction` (torques,
        springs, tangential forces, limits), else None. The branch codes (7th)
        are None unless ``want_branch``.
        """
        fric = cand.springs is not None
        i, j = cand.i, cand.j
        if not len(i):                  # no candidate pairs: no law call
            return self._no_pairs(x, fric, want_branch)
        # component-wise (structure of arrays): contiguous gathers are 5x faster
        xt, dim = np.ascontiguousarray(x.T), x.shape[1]
        dx = [xt[k].take(i) - xt[k].take(j) for k in range(dim)]
        for k in self._pax:
            dx[k] -= self._len[k] * np.rint(dx[k] / self._len[k])
        r = np.sqrt(sum(d * d for d in dx))
        delta = cand.radsum - r
        if self._damped:
            vt = np.ascontiguousarray(v.T)
            vn = -sum((vt[k].take(i) - vt[k].take(j)) * dx[k] for k in range(dim)) / r
        else:
            vn = 0.0
        kw = dict(want_load=fric, want_branch=want_branch)
        load = None
        if len(cand.groups) == 1:
            c = cand.groups[0].coeffs
            res = law.contact_force(c, delta, vn, hd, ht if c.adhesion == "jumpin" else None,
                                    cand.a12, update, **kw)
            fpair, dm, en, br, k2 = res.force, res.dmax, res.energy, res.branch, res.k2
            load = res.load
            tn = res.touched if c.adhesion == "jumpin" else ht
            k2 = np.broadcast_to(k2, delta.shape)
        else:
            m = len(delta)
            fpair, dm, en, k2 = np.zeros(m), hd.copy(), np.zeros(m), np.zeros(m)
            br = np.zeros(m, np.int8) if want_branch else None
            tn = ht.copy()
            load = np.zeros(m) if fric else None
            for g in cand.groups:
                s, c = g.sel, g.coeffs
                jump = c.adhesion == "jumpin"
                res = law.contact_force(c, delta[s], vn if np.ndim(vn) == 0 else vn[s], hd[s],
                                        ht[s] if jump else None, cand.a12[s], update, **kw)
                fpair[s], dm[s], en[s], k2[s] = res.force, res.dmax, res.energy, res.k2
                if want_branch:
                    br[s] = res.branch
                if jump:
                    tn[s] = res.touched
                if fric:
                    load[s] = res.load
        fr = fpair / r
        n = x.shape[0]
        F = np.empty((n, dim))
        for k in range(dim):
            fk = dx[k] * fr
            F[:, k] = np.bincount(i, fk, n) - np.bincount(j, fk, n)
        tang = None
        if fric:
            tang, en = pair_friction.friction_forces(
                self.radius, self.dt, self._layout, cand.springs, omega, i, j, cand.a12, v, dx,
                r, delta, load, hx, update, F, en)
        return F, delta, fpair, dm, tn, en, br, k2, tang

    def _no_pairs(self, x, fric, want_branch):
        """What :meth:`_compute` returns for an empty candidate list."""
        z, n = np.zeros(0), len(x)
        tang = pair_friction.empty(n, self._layout, self._tt.rolling,
                                   self._tt.twisting) if fric else None
        return (np.zeros(x.shape), z, z, z, np.zeros(0, np.int8), z,
                np.zeros(0, np.int8) if want_branch else None, z, tang)

    def _post_force(self, F):
        """fix gravity, then fix freeze (in this order)."""
        F = F.copy()
        mob = ~self.frozen
        if self.gravity is not None:
            F[mob] += self.mass[mob, None] * self.gravity
        F[self.frozen] = 0.0
        return F

    def _post_torque(self, T):
        """fix freeze zeroes the torque of frozen atoms too."""
        T = T.copy()
        T[self.frozen] = 0.0
        return T

    def _force(self, update):
        # a step reads no branch codes: the law skips them
        F, delta, fpair, dm, tn, en, _, k2, tang = self._compute(
            self.x, self.v, self._cand, self._hd, self._ht, update, self.omega, self._hx,
            want_branch=False)
        if update:
            self._hd, self._ht = dm, tn
            if tang is not None:
                self._hx = tang.springs
        self._pair_f = F
        T = None if tang is None else tang.torque
        pe = float(np.sum(en))
        if self._walls is not None:
            F, T = self._with_walls(F, T)
            e_w, hist, self.wall_forces, _ = self._walls.compute(
                self.x, self.v, self.omega, self.radius, self._dt, self.ntimestep,
                self._wall_hist, update, F, T)
            pe += e_w
            if update:
                self._wall_hist = hist
            # once per run (setup() starts one)
            if not self._behind_warned:
                self._behind_warned = self._walls.warn_behind(self.ntimestep)
        if T is not None:
            self.torque = self._post_torque(T)
        self.f = self._post_force(F)
        self.pe = pe
        self.ncontacts = int(np.count_nonzero(delta > self._cand.da))
        self.nevaluations += self.ncontacts
        self._forces_ready = True

    def _with_walls(self, F, T):
        """Copies of the pair forces and torques for the walls to add to."""
        if self._walls.friction:
            T = np.zeros((len(F), 3)) if T is None else T.copy()
        return F.copy(), T

    # ------------------------------------------------------------ time steps
    def setup(self):
        """LAMMPS setup: wrap and re-neighbour, then forces without history update."""
        self._behind_warned = False
        self._reneighbor()
        self._force(update=False)

    def step(self):
        """One velocity-Verlet step (``fix nve/sphere``), history updated.

        No setup is done, except on the very first call of an engine whose
        forces were never computed (then :meth:`setup` runs first, as every
        LAMMPS run starts with one).
        """
        if not self._forces_ready:
            self.setup()
        dtfm = self._dtfm[:, None]
        self.v += dtfm * self.f
        self.x += self._dt * self.v
        if self._rotate:
            self.omega += self._dtirot[:, None] * self.torque
        self.ntimestep += 1
        self.time += self.dt
        if self._need_reneighbor():
            self._reneighbor()
        self._force(update=True)
        self.v += dtfm * self.f
        if self._rotate:
            self.omega += self._dtirot[:, None] * self.torque

    def run(self, nsteps):
        """LAMMPS ``run nsteps``: :meth:`setup`, then ``nsteps`` :meth:`step` calls."""
        nsteps = int(nsteps)
        if nsteps < 0:
            raise ValueError(f"nsteps ({nsteps}) must be >= 0")
        self.setup()
        for _ in range(nsteps):
            self.step()

    # ----------------------------------------------------------- observables
    @property
    def ke(self):
        """Translational kinetic energy sum(m v^2 / 2) of the mobile atoms, energy."""
        mob = ~self.frozen
        return float(0.5 * np.sum(self.mass[mob, None] * self.v[mob] ** 2))

    @property
    def ke_rot(self):
        """Rotational kinetic energy sum(0.2 m a^2 |omega|^2) of the mobile atoms, energy."""
        mob = ~self.frozen
        return float(0.2 * np.sum(self.mass[mob] * self.radius[mob] ** 2
                                  * np.sum(self.omega[mob] ** 2, axis=1)))

    def _spring_views(self):
        """(xi, xi_r, xi_o) dicts of the engine's springs (see :attr:`tangential_history`)."""
        if self._pending_xi is not None:
            return self._layout.views(*self._pending_xi, self._key_base)
        if self._cand is None:
            lay = self._layout
            return {}, ({} if lay.roll is not None else None), \
                ({} if lay.twist is not None else None)
        return self._layout.views(self._cand.key, self._hx, self._key_base)

    def _set_springs(self, which, value):
        """Replace one spring's history (0 tangential, 1 rolling, 2 twisting)."""
        views = list(self._spring_views())
        views[which] = value
        keys, vals = self._layout.arrays(self._key_base, *views)
        if self._cand is None:
            self._pending_xi = (keys, vals)
        else:
            self._hx = xi_to(self._cand.key, keys, vals)

    @property
    def tangential_history(self):
        """``{(id_i, id_j): xi}`` (id_i < id_j, xi seen from id_i) of all non-zero springs.

        Empty without friction. Assign a dict ``{(a, b): xi seen from a}`` to
        set it (keys with a > b are negated into the id_i orientation).
        """
        return self._spring_views()[0] if self._friction else {}

    @tangential_history.setter
    def tangential_history(self, xi):
        if not self._friction:
            if xi:
                raise ValueError("tangential history given, but no type pair has friction")
            return
        self._set_springs(0, xi)

    def _resistance(which, name, symbol):   # noqa: N805 - a property factory of the class body
        """The rolling (which = 1) or twisting (2) spring history as a property."""
        col = "roll" if which == 1 else "twist"

        def get(self):
            return (self._spring_views()[which] or {}) if self._friction else {}

        def put(self, value):
            if getattr(self._layout, col) is None:
                if value:
                    raise ValueError(f"{name} history given, but no type pair has {name} "
                                     "resistance")
                return
            self._set_springs(which, value)

        return property(get, put, doc=f"""``{{(id_i, id_j): {symbol}}}`` of all non-zero
        {name} springs (the same seen from either grain; empty without {name}
        resistance). Assignable, keys in either order.""")

    rolling_history = _resistance(1, "rolling", "xi_r")
    twisting_history = _resistance(2, "twisting", "xi_o")
    del _resistance

    @property
    def unwrapped_x(self):
        """Positions with the periodic images undone (continuous trajectories)."""
        return self.x + self.image * self._len

    @property
    def pair_forces(self):
        """Pair forces of the last evaluation (no gravity, no freeze)."""
        return self._pair_f

    @property
    def history(self):
        """``{(id_i, id_j): (dmax, touched)}`` of all non-zero contact histories."""
        if self._pending is not None:
            keys, hd, ht = self._pending
        elif self._cand is None:
            return {}
        else:
            nz = (self._hd != 0.0) | (self._ht != 0)
            keys, hd, ht = self._cand.key[nz], self._hd[nz], self._ht[nz]
        return {(int(k // self._key_base), int(k % self._key_base)): (float(d), int(t))
                for k, d, t in zip(keys, hd, ht)}

    @history.setter
    def history(self, hist):
        keys, hd, ht = history_arrays(hist, self._key_base)
        if self._cand is None:
            self._pending = (keys, hd, ht)
        else:
            self._hd, self._ht = history_to(self._cand.key, keys, hd, ht)

    # ------------------------------------------------------ pure evaluation
    def evaluate(self, x, v, history, update=True, *, omega=None, xi=None, roll=None,
                 twist=None, step=None, wall_history=None) -> Evaluation:
        """One force evaluation from a given state, without touching the engine.

        Parameters
        ----------
        x, v : array_like (N, dim)
            Positions (wrapped or not) and velocities.
        history : dict
            ``{(id_i, id_j): (dmax, touched)}`` (or ``dmax`` alone).
        update : bool
            Real step (True) or LAMMPS setup / ``run 0`` (False: history kept).
        omega : array_like (N, 3), optional
            Angular velocities (friction of pairs or walls only); default 0.
        xi : dict, optional
            Tangential springs ``{(a, b): xi seen from atom a}`` (friction
            only; a > b is negated into the orientation of the lower ID, so
            LAMMPS's (owner, partner) springs can be passed as they are).
        roll, twist : dict, optional
            Rolling and twisting springs ``{(a, b): xi_r}``, ``{(a, b): xi_o}``
            (with those resistances only; the same seen from either grain, so
            the key's order does not matter).
        step : int, optional
            LAMMPS time step of the evaluation, which places moving walls;
            default :attr:`ntimestep`.
        wall_history : WallHistory, optional
            Wall contact history before the evaluation (walls only); default
            none.

        Returns
        -------
        Evaluation
        """
        x = check_array("x", x, self.x.shape)
        v = check_array("v", v, self.x.shape)
        v[self.frozen] = 0.0
        cand = self._candidates(x, self._da_max)
        keys, hd0, ht0 = history_arrays(history, self._key_base)
        hd, ht = history_to(cand.key, keys, hd0, ht0)
        hx, w = None, None
        if self._rotate:
            w = np.zeros((len(x), 3)) if omega is None else check_array("omega", omega,
                                                                         (len(x), 3))
            w[self.frozen] = 0.0
        elif omega is not None:
            raise ValueError("omega given, but no type pair or wall has friction")
        if self._friction:
            xkeys, xv = self._layout.arrays(self._key_base, xi, roll, twist)
            hx = xi_to(cand.key, xkeys, xv)
        elif xi or roll or twist:
            raise ValueError("xi (roll, twist) given, but no type pair has friction")
        F, delta, fpair, dm, tn, en, br, k2, tang = self._compute(x, v, cand, hd, ht, update,
                                                                  w, hx)
        if update:
            nz = (dm != 0.0) | (tn != 0)
            hist_new = {(int(k // self._key_base), int(k % self._key_base)): (float(d), int(t))
                        for k, d, t in zip(cand.key[nz], dm[nz], tn[nz])}
        else:
            hist_new = history_view(keys, hd0, ht0, self._key_base)
        sel = delta > cand.da
        extra = {}
        if tang is not None:
            lay = self._layout
            xi_new, roll_new, twist_new = lay.views(
                *((cand.key, tang.springs) if update else (xkeys, xv)), self._key_base)
            extra = dict(pair_torques=tang.torque, ft=tang.ft[sel],
                         xi=tang.springs[sel, 0:3], slip=tang.slip[sel], xi_new=xi_new,
                         roll_new=roll_new, twist_new=twist_new)
            if lay.roll is not None:
                extra.update(roll_torque=tang.roll_torque[sel], roll_slip=tang.roll_slip[sel],
                             xi_r=tang.springs[sel, lay.roll])
            if lay.twist is not None:
                extra.update(twist_torque=tang.twist_torque[sel],
                             twist_slip=tang.twist_slip[sel], xi_o=tang.springs[sel, lay.twist])
        Ft, T, pe = F, None if tang is None else tang.torque, float(np.sum(en))
        if self._walls is not None:
            if wall_history is not None and not isinstance(wall_history, WallHistory):
                raise ValueError("wall_history: expected a WallHistory")
            whist = self._walls.check_history(wall_history)
            Ft, T = self._with_walls(F, T)
            e_w, _, _, extra["walls"] = self._walls.compute(
                x, v, w, self.radius, self._dt, self.ntimestep if step is None else int(step),
                whist, update, Ft, T, details=True)
            self._walls.warn_behind(self.ntimestep if step is None else int(step))
            pe += e_w
        elif wall_history is not None:
            raise ValueError("wall_history given, but the engine has no walls")
        if T is not None:
            extra["torques"] = self._post_torque(T)
        return Evaluation(
            forces=self._post_force(Ft), history_new=hist_new, pe=pe,
            pairs=np.stack([self.ids[cand.i[sel]], self.ids[cand.j[sel]]], axis=1),
            delta=delta[sel], f=fpair[sel], dmax=dm[sel], branch=br[sel], pair_forces=F,
            index=np.stack([cand.i[sel], cand.j[sel]], axis=1), touched=tn[sel],
            energy=en[sel], k2=np.asarray(k2)[sel], **extra)

    # ----------------------------------------------------------------- walls
    @property
    def walls(self):
        """The engine's walls (a tuple of PlaneWall; empty without walls)."""
        return () if self._walls is None else self._walls.walls

    @property
    def wall_history(self):
        """Per-grain wall history (a WallHistory, rows = walls), or None without walls.

        Assign a WallHistory of the same shapes to set it (e.g. LAMMPS's).
        """
        return self._wall_hist

    @wall_history.setter
    def wall_history(self, hist):
        if self._walls is None:
            raise ValueError("wall_history: the engine has no walls")
        self._wall_hist = self._walls.check_history(hist)


class _ReferenceTwoGrain:
    """The collision of a :class:`mesocontact.engines.lammps.TwoGrainSetup` in the
    reference engine, advanced in chunks like :class:`~mesocontact.engines.lammps.LammpsTwoGrain`:
    ``advance(n)`` returns n rows of (delta, vn, fn, pe)."""

    def __init__(self, setup):
        (x1, x2), (v1, v2) = setup.initial_state()
        self.engine = ReferenceEngine(
            x=np.array([[x1, 0.0, 0.0], [x2, 0.0, 0.0]]),
            v=np.array([[v1, 0.0, 0.0], [v2, 0.0, 0.0]]),
            radius=np.array([setup.radius1, setup.radius2]),
            mass=np.array([setup.mass1, setup.mass2]),
            params=setup.params, dt=setup.dt, ids=np.array([1, 2]), types=np.array([1, 2]),
            frozen=np.array([False, setup.frozen2]))
        self.asum = setup.radius1 + setup.radius2

    def advance(self, nsteps: int) -> np.ndarray:
        eng = self.engine
        rows = np.empty((nsteps, 4))
        # no eng.setup(): "run N pre no" skips LAMMPS's setup (run.cpp); step() sets up once
        for k in range(nsteps):
            eng.step()
            dx = eng.x[0] - eng.x[1]
            r = math.sqrt(dx @ dx)
            n = dx / r
            rows[k] = (self.asum - r, -(eng.v[0] - eng.v[1]) @ n, eng.f[0] @ n, eng.pe)
        return rows

    def close(self):
        pass
