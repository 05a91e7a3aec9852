"""Plane walls for the reference engine, replicating LAMMPS ``fix wall/gran/luding``.

A wall contact is computed with the same law as a grain contact
(docs/model.md sec. 11): the wall is a grain of infinite mass and infinite
radius, so for a grain of radius ``a_i`` at distance ``d`` from the plane

* overlap ``delta = a_i - d``, normal ``n`` from the wall to the grain
  (``+e_axis`` for a ``"lo"`` wall, ``-e_axis`` for a ``"hi"`` wall);
* reduced radius ``a12 = 2 a_i``, reduced mass ``mr = m_i``;
* the wall's velocity takes the place of ``v_j`` in ``vn = -(v_i - v_w) . n``
  and in the slip velocity ``v_t = v_r + vn n + n x (a_i w_i)``;
* the normal force ``f n`` (:func:`mesocontact.law.contact_force`) and the
  tangential force ``f_t`` (:func:`mesocontact.law.tangential_force`) act on
  the grain, the torque ``-a_i n x f_t`` turns it;
* with rolling and twisting resistance (docs/model.md sec. 12) the torques of
  :func:`mesocontact.law.resistance_torques` with the arm ``a' = a12/2 = a_i``
  and ``w = w_i`` (a plane wall does not rotate) turn it too;
* a grain whose centre lies behind the plane (``d < 0``) is on the wrong
  side: no contact, no force, its history with that wall cleared; the engine
  warns once per run (:class:`WallSideWarning`);
* history (``dmax``, jump-in ``touched``, the springs ``xi``, ``xi_r``, ``xi_o``) is kept per grain
  and wall, written in real steps only (docs/model.md sec. 3.3) and cleared
  when the grain is out of reach, ``d >= a_i + fa/kca`` (``d >= a_i`` without
  adhesion); a grain in reach but apart keeps no ``dmax`` and no spring;
* the energy is that of the law, as between grains (sec. 7).

The order of operations is that of ``FixWallGranLuding::apply`` and
``touch`` (lammps_src/fix_wall_gran_luding_contact.cpp), evaluated for all grains
in reach of a wall at once (no loop over grains).  :class:`PlaneWall`
describes one wall; :class:`WallSet` is what
:class:`~mesocontact.engines.reference.ReferenceEngine` computes them with.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import law
from .._warn import warn_caller
from ..params import Params
from ._arrays import cross_rows

__all__ = ["PlaneWall", "WallContacts", "WallHistory", "WallSet", "WallSideWarning"]

_AXES = "xyz"
_LAMMPS_ID = re.compile(r"^[A-Za-z0-9_]+$")


def _finite(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"PlaneWall: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"PlaneWall: {name} ({value!r}) must be finite")
    return value


def _time_step(dt):
    """The time step a moving wall is advanced with: finite and > 0."""
    dt = _finite("dt", dt)
    if not dt > 0.0:
        raise ValueError(f"PlaneWall: dt ({dt!r}) must be > 0")
    return dt


class WallSideWarning(RuntimeWarning):
    """Grains lie behind a plane wall: it does not act on them (docs/model.md sec. 11).

    A grain gets there by moving through the wall in one step (the time step
    too large for its speed) or by being placed there."""


@dataclass(frozen=True)
class PlaneWall:
    """A plane wall that touches grains with the gran/luding law (``fix wall/gran/luding``).

    Parameters
    ----------
    params : Params
        Coefficients of the grain-wall contact (they need not equal the
        grains' own; LAMMPS reads them as the fix's coefficient words).
    axis : int
        Normal of the plane: 0, 1 or 2 (x, y, z).
    position : float
        Coordinate of the plane along ``axis`` at step 0, distance.
    side : {"lo", "hi"}
        ``"lo"`` pushes grains towards +axis (the grains are above it; LAMMPS
        ``zplane p NULL``), ``"hi"`` towards -axis (LAMMPS ``zplane NULL p``).
    velocity : float
        Constant speed of the plane along +axis (a piston), distance/time;
        0 for a fixed plane.
    shear : sequence of 3 floats
        In-plane velocity of the wall surface (LAMMPS ``shear dim v``),
        distance/time.  Its component along ``axis`` must be 0 (a wall moves
        along its normal with ``velocity``), and at most one component may be
        nonzero (``shear dim v`` moves a wall along one axis: the same wall
        must run in both engines).

    Notes
    -----
    The moving plane replicates what LAMMPS does with an equal-style variable
    as a side of the wall.  :meth:`lammps_commands` defines that variable as
    ``variable ID_pos equal P+(V*DT)*step`` (P, V, DT the position, velocity
    and time step written with ``repr``, which LAMMPS parses back exactly),
    so at time step ``s`` the plane is at ``P + (V*DT)*s``, evaluated in this
    order in both engines (:meth:`position_at`), and LAMMPS takes the wall's
    normal velocity as the change over the last step,
    ``(x(s) - x(s-1)) / DT`` (:meth:`normal_velocity_at`), which is ``V`` only
    to round-off.  The time step is not part of the wall: the engine that
    moves it supplies ``dt``.

    Raises
    ------
    ValueError
        For an argument outside its rule (named, with its value).
    """

    params: Params
    axis: int
    position: float
    side: str = "lo"
    velocity: float = 0.0
    shear: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        s = object.__setattr__
        if not isinstance(self.params, Params):
            raise ValueError(f"PlaneWall: params must be a Params, got {type(self.params).__name__}")
        axis = self.axis
        if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) or axis not in (0, 1, 2):
            raise ValueError(f"PlaneWall: axis ({axis!r}) must be 0, 1 or 2 (x, y or z)")
        s(self, "axis", int(axis))
        s(self, "position", _finite("position", self.position))
        if self.side not in ("lo", "hi"):
            raise ValueError(f"PlaneWall: side ({self.side!r}) must be 'lo' (grains on the +axis "
                             "side) or 'hi' (grains on the -axis side)")
        s(self, "velocity", _finite("velocity", self.velocity))
        try:
            shear = tuple(self.shear)
        except TypeError:
            raise ValueError(f"PlaneWall: shear must be 3 numbers, got {self.shear!r}") from None
        if len(shear) != 3:
            raise ValueError(f"PlaneWall: shear must be 3 numbers, got {len(shear)}")
        shear = tuple(_finite(f"shear[{k}]", c) for k, c in enumerate(shear))
        if shear[self.axis] != 0.0:
            raise ValueError(
                f"PlaneWall: shear[{self.axis}] ({shear[self.axis]!r}) must be 0: shear moves the "
                f"wall within its plane and {_AXES[self.axis]} is its normal (use velocity)")
        if sum(c != 0.0 for c in shear) > 1:
            raise ValueError(f"PlaneWall: shear {shear} has two in-plane components; LAMMPS's "
                             "'shear dim v' moves a wall along one axis")
        s(self, "shear", shear)

    # ----------------------------------------------------------------- motion
    @property
    def sign(self) -> float:
        """+1 for a ``"lo"`` wall, -1 for ``"hi"``: the normal is ``sign * e_axis``."""
        return 1.0 if self.side == "lo" else -1.0

    @property
    def moving(self) -> bool:
        """True if the plane moves along its normal (``velocity != 0``)."""
        return self.velocity != 0.0

    @property
    def friction(self) -> bool:
        """True if the wall contact has tangential friction."""
        return self.params.kt is not None

    def position_at(self, step, dt) -> float:
        """Position of the plane at time step ``step`` (``P + (V*dt)*step``), distance."""
        if not self.moving:
            return self.position
        return self.position + (self.velocity * _time_step(dt)) * float(step)

    def normal_velocity_at(self, step, dt) -> float:
        """Speed along +axis that LAMMPS gives the plane at ``step``:
        ``(x(step) - x(step - 1)) / dt``, distance/time (0 if fixed)."""
        if not self.moving:
            return 0.0
        return (self.position_at(step, dt) - self.position_at(step - 1, dt)) / _time_step(dt)

    def velocity_at(self, step, dt, dim=3) -> np.ndarray:
        """Velocity of the wall surface at ``step`` (shear plus normal motion), shape (dim,)."""
        vw = np.array(self.shear[:dim], dtype=float)
        vw[self.axis] = self.normal_velocity_at(step, dt)
        return vw

    # ------------------------------------------------------------- LAMMPS text
    def lammps_commands(self, fix_id, dt=None, *, group="all", contacts=False) -> list:
        """The LAMMPS commands that make this wall.

        ``[variable ID_pos equal ...,] fix ID group wall/gran/luding <coeffs>
        xplane|yplane|zplane lo hi [shear dim v] [contacts]``, then
        ``fix_modify ID energy yes`` (the wall energy joins ``thermo pe``, as
        :attr:`ReferenceEngine.pe` includes it).  The coefficients are
        :meth:`Params.pair_coeff`; all numbers are written with ``repr`` and
        parse back exactly.

        Parameters
        ----------
        fix_id : str
            LAMMPS fix ID (letters, digits, underscores).
        dt : float
            Time step, time; needed for a moving plane (its variable).
        group : str
            LAMMPS group of the grains that feel the wall.
        contacts : bool
            Add the ``contacts`` keyword (per-atom array: delta, dmax, k2,
            branch, fn of each grain's wall contact).

        Returns
        -------
        list of str
        """
        for what, name in (("fix_id", fix_id), ("group", group)):
            if not isinstance(name, str) or not _LAMMPS_ID.match(name):
                raise ValueError(f"PlaneWall.lammps_commands: {what} ({name!r}) must be letters, "
                                 "digits and underscores")
        cmds = []
        if self.moving:
            if dt is None:
                raise ValueError("PlaneWall.lammps_commands: a moving wall needs dt (its position "
                                 "variable is P+(V*dt)*step)")
            dt = _time_step(dt)
            name = f"{fix_id}_pos"
            cmds.append(f"variable {name} equal "
                        f"{self.position!r}+({self.velocity!r}*{dt!r})*step")
            where = f"v_{name}"
        else:
            where = repr(self.position)
        lo, hi = (where, "NULL") if self.side == "lo" else ("NULL", where)
        words = [f"fix {fix_id} {group} wall/gran/luding {self.params.pair_coeff()}",
                 f"{_AXES[self.axis]}plane {lo} {hi}"]
        sheared = [k for k in range(3) if self.shear[k] != 0.0]     # at most one
        if sheared:
            k = sheared[0]
            words.append(f"shear {_AXES[k]} {self.shear[k]!r}")
        if contacts:
            words.append("contacts")
        cmds += [" ".join(words), f"fix_modify {fix_id} energy yes"]
        return cmds

    def lammps_vector_slice(self) -> slice:
        """Where this wall's force is in the fix's global vector (0-based):
        ``f_ID[1..3]`` for a ``lo`` wall, ``f_ID[4..6]`` for ``hi``."""
        return slice(0, 3) if self.side == "lo" else slice(3, 6)


# --------------------------------------------------------------------- results
class WallHistory(NamedTuple):
    """Contact history of every grain with every wall (row k: wall k, column: grain).

    ``dmax`` (nw, N) distance; ``touched`` (nw, N) int8 (jump-in only, else
    0); ``xi`` (nw, N, 3) tangential springs (distance), or None when no wall
    has friction; ``xi_r`` (nw, N, 3) and ``xi_o`` (nw, N) the rolling and
    twisting springs, or None when no wall has that resistance.
    """

    dmax: np.ndarray
    touched: np.ndarray
    xi: np.ndarray | None = None
    xi_r: np.ndarray | None = None
    xi_o: np.ndarray | None = None


class WallContacts(NamedTuple):
    """Per-wall results of one force evaluation, as ``fix wall/gran/luding`` reports them.

    Arrays of shape (nw, N) hold, like the fix's per-atom ``contacts`` array,
    each grain's contact with wall k, zero for grains out of reach:

    delta : overlap ``a_i - d``, distance.
    dmax : the law's history overlap of this evaluation (what a real step
        stores; LAMMPS's array shows the same in setup), distance.
    k2 : un/reloading stiffness (0 unless in contact), force/distance.
    branch : int8 branch code (0 none, 1 loading, 2 k2, 3 tensile, 4 adhesion).
    fn : normal force (repulsive > 0, along the wall normal), force.
    reach : bool, the grain is within ``a_i + fa/kca`` of the wall.

    And per wall: ``force`` (nw, dim), the force the grains exert on the wall
    (the fix's global vector; minus the sum of the wall forces on the grains);
    ``energy`` (nw,) the recoverable energy of its contacts (the fix's
    scalar); ``ncontact`` (nw,) the number of contacts with ``delta > 0``.
    ``history`` is the wall history after the evaluation (the given one,
    unchanged, if it was not a real step).  With friction on some wall,
    ``ft`` (nw, N, 3) is the tangential force on each grain and ``slip``
    (nw, N) says where it sits on the Coulomb limit (None otherwise); with
    rolling (twisting) resistance on some wall ``roll_slip`` (``twist_slip``),
    (nw, N), says where ``f_r`` (``f_o``) sits on its limit.
    """

    delta: np.ndarray
    dmax: np.ndarray
    k2: np.ndarray
    branch: np.ndarray
    fn: np.ndarray
    reach: np.ndarray
    force: np.ndarray
    energy: np.ndarray
    ncontact: np.ndarray
    history: WallHistory
    ft: np.ndarray | None = None
    slip: np.ndarray | None = None
    roll_slip: np.ndarray | None = None
    twist_slip: np.ndarray | None = None


class _WallLaw(NamedTuple):
    """A wall's law coefficients and reach (internal)."""

    coeffs: law.Coeffs
    tang: law.TangentialCoeffs | None
    roll: law.RollingCoeffs | None
    twist: law.TwistingCoeffs | None
    range: float        # fa / kca (0 without adhesion), as the fix's coeffs.range
    jumpin: bool
    moving_v: bool      # the wall velocity enters (damping or friction)


# ------------------------------------------------------------------- the walls
class WallSet:
    """The walls of one engine: their law coefficients and the force evaluation.

    Parameters
    ----------
    walls : sequence of PlaneWall
    n : int
        Number of grains.
    dim : int
        Dimension of the positions (2 or 3).
    periodic : sequence of bool
        Which axes wrap (a wall along a periodic axis is an error, as in LAMMPS).
    """

    def __init__(self, walls, n, dim, periodic):
        walls = tuple(walls)
        for k, w in enumerate(walls):
            if not isinstance(w, PlaneWall):
                raise ValueError(f"walls[{k}]: expected a PlaneWall, got {type(w).__name__}")
            if w.axis >= dim:
                raise ValueError(f"walls[{k}]: axis {w.axis} does not exist in {dim}-d positions")
            if periodic[w.axis]:
                raise ValueError(f"walls[{k}]: cannot put a wall across the periodic axis "
                                 f"{_AXES[w.axis]}")
            if w.friction and dim != 3:
                raise ValueError(f"walls[{k}]: friction (kt, mu, gamma_t) needs 3-d positions")
            if any(c != 0.0 for c in w.shear[dim:]):
                raise ValueError(f"walls[{k}]: shear {w.shear} has a component outside {dim}-d")
        self.walls = walls
        self.n, self.dim = int(n), int(dim)
        #: how many grains the last :meth:`compute` found behind some wall
        self.behind = 0
        self.friction = any(w.friction for w in walls)
        self.rolling = any(w.params.kr is not None for w in walls)
        self.twisting = any(w.params.ko is not None for w in walls)
        self._laws = []
        for w in walls:
            c, p = law.coeffs(w.params), w.params
            fric = w.friction
            rng = c.fa / c.kca if c.adhesion != "none" else 0.0
            damped = c.damping != 0.0 or (fric and p.gamma_t != 0.0)
            self._laws.append(_WallLaw(
                c, law.tangential_coeffs(p) if fric else None,
                law.rolling_coeffs(p) if p.kr is not None else None,
                law.twisting_coeffs(p) if p.ko is not None else None, rng,
                c.adhesion == "jumpin", damped or fric))

    def __len__(self):
        return len(self.walls)

    def empty_history(self) -> WallHistory:
        """No wall contact yet (what a new fix holds)."""
        nw, n = len(self.walls), self.n
        return WallHistory(np.zeros((nw, n)), np.zeros((nw, n), np.int8),
                           np.zeros((nw, n, 3)) if self.friction else None,
                           np.zeros((nw, n, 3)) if self.rolling else None,
                           np.zeros((nw, n)) if self.twisting else None)

    def check_history(self, hist) -> WallHistory:
        """``hist`` as a WallHistory of the right shapes (None: empty)."""
        if hist is None:
            return self.empty_history()
        nw, n = len(self.walls), self.n
        if not isinstance(hist, WallHistory):
            raise ValueError(f"wall_history: expected a WallHistory, got {type(hist).__name__}")
        dm = np.array(hist.dmax, dtype=float)
        tc = np.array(hist.touched, dtype=np.int8)
        if dm.shape != (nw, n) or tc.shape != (nw, n):
            raise ValueError(f"wall_history: dmax and touched must have shape {(nw, n)}, got "
                             f"{dm.shape} and {tc.shape}")
        if not (np.all(np.isfinite(dm)) and np.all(dm >= 0.0)):
            raise ValueError("wall_history: dmax must be finite and >= 0")
        springs = []
        for name, on, shape, what in (("xi", self.friction, (nw, n, 3), "friction"),
                                      ("xi_r", self.rolling, (nw, n, 3), "rolling resistance"),
                                      ("xi_o", self.twisting, (nw, n), "twisting resistance")):
            given = getattr(hist, name)
            if on:
                a = np.zeros(shape) if given is None else np.array(given, dtype=float)
                if a.shape != shape or not np.all(np.isfinite(a)):
                    raise ValueError(f"wall_history: {name} must be finite with shape {shape}")
                springs.append(a)
            elif given is not None and np.any(given):
                raise ValueError(f"wall_history: springs {name} given, but no wall has {what}")
            else:
                springs.append(None)
        return WallHistory(dm, tc, *springs)

    def compute(self, x, v, omega, radius, dt, step, hist, update, F, T=None, details=False):
        """All wall forces of one evaluation, added to F (and T) in place.

        Parameters
        ----------
        x, v : ndarray (N, dim)
            Positions and velocities the evaluation sees.
        omega : ndarray (N, 3) or None
            Angular velocities (read only if some wall has friction).
        radius : ndarray (N,)
        dt : float
            Time step (springs advance by ``v_t dt``; a moving wall's velocity).
        step : int
            LAMMPS time step of the evaluation (a moving wall's position).
        hist : WallHistory
            History before the evaluation.
        update : bool
            Real step (history written) or setup (history kept).
        F : ndarray (N, dim)
            Forces so far (the pair forces); the wall forces are added, wall
            after wall, as the fixes run in LAMMPS.
        T : ndarray (N, 3), optional
            Torques so far; needed if some wall has friction.
        details : bool
            Also gather the per-grain :class:`WallContacts` arrays and branches.

        Returns
        -------
        energy : float
            Recoverable energy of all wall contacts.
        history : WallHistory
            After the evaluation (``hist`` itself if not ``update``).
        force : ndarray (nw, dim)
            Force the grains exert on each wall.
        contacts : WallContacts or None
            With ``details``.
        """
        nw, n, dim = len(self.walls), self.n, self.dim
        new = self.empty_history() if update else hist
        on_wall = np.zeros((nw, dim))
        energy = np.zeros(nw)
        if details:
            out = {k: np.zeros((nw, n)) for k in ("delta", "dmax", "k2", "fn")}
            branch = np.zeros((nw, n), np.int8)
            reach_all = np.zeros((nw, n), bool)
            ncontact = np.zeros(nw, np.int64)
            ft_all = np.zeros((nw, n, 3)) if self.friction else None
            slip_all = np.zeros((nw, n), bool) if self.friction else None
            limits = {k: np.zeros((nw, n), bool) if on else None
                      for k, on in (("roll", self.rolling), ("twist", self.twisting))}
        behind = None
        for k, (w, wl) in enumerate(zip(self.walls, self._laws)):
            axis, sgn = w.axis, w.sign
            pos = w.position_at(step, dt)
            xa = x[:, axis]
            dist = xa - pos if sgn > 0.0 else pos - xa
            # a centre behind the plane is on the wrong side: no contact
            wrong = dist < 0.0
            if wrong.any():
                behind = wrong if behind is None else behind | wrong
                near = np.flatnonzero((dist < radius + wl.range) & ~wrong)
            else:
                near = np.flatnonzero(dist < radius + wl.range)
            if near.size == 0:
                continue
            a = radius[near]
            delta = a - dist[near]
            vr = vn = None
            if wl.moving_v:
                vr = v[near] - w.velocity_at(step, dt, dim)
                vn = -(sgn * vr[:, axis])             # -(v_r . n), n = sgn e_axis
            fric = wl.tang is not None
            # the law's state update is always computed (LAMMPS reports it in
            # setup too); it is stored only in real steps
            res = law.contact_force(wl.coeffs, delta, 0.0 if vn is None else vn,
                                    hist.dmax[k, near],
                                    hist.touched[k, near] if wl.jumpin else None,
                                    2.0 * a, True, want_load=fric, want_branch=details)
            fw = np.zeros((near.size, dim))
            fw[:, axis] = sgn * res.force
            e_k = float(np.sum(res.energy))
            if update:
                new.dmax[k, near] = res.dmax
                if wl.jumpin:
                    new.touched[k, near] = res.touched
            if fric:
                c = np.flatnonzero(delta > 0.0)
                if c.size:
                    rt = self._friction(k, w, wl, near[c], a[c], vr[c], vn[c], res.load[c], omega,
                                        dt, hist, new, update, fw, c, T)
                    e_k += float(np.sum(rt.energy))
                    if details:
                        ft_all[k, near[c]] = rt.force
                        slip_all[k, near[c]] = rt.slip
                        for key, lim in rt.limits.items():
                            limits[key][k, near[c]] = lim
            F[near] += fw
            on_wall[k] = -np.sum(fw, axis=0)
            energy[k] = e_k
            if details:
                contact = delta > 0.0
                out["delta"][k, near] = delta
                out["dmax"][k, near] = res.dmax
                out["k2"][k, near] = np.where(contact, res.k2, 0.0)
                out["fn"][k, near] = res.force
                branch[k, near] = res.branch
                reach_all[k, near] = True
                ncontact[k] = int(np.count_nonzero(contact))
        self.behind = 0 if behind is None else int(np.count_nonzero(behind))
        contacts = None
        if details:
            contacts = WallContacts(out["delta"], out["dmax"], out["k2"], branch, out["fn"],
                                    reach_all, on_wall, energy, ncontact, new, ft_all, slip_all,
                                    limits["roll"], limits["twist"])
        return float(np.sum(energy)), new, on_wall, contacts

    def warn_behind(self, step):
        """Warn (:class:`WallSideWarning`) about the grains the last :meth:`compute`
        found behind a wall; returns whether it warned."""
        if not self.behind:
            return False
        n = self.behind
        warn_caller(f"{n} grain{'' if n == 1 else 's'} found behind a plane wall at step {step}; "
                    "the wall does not act on them (a grain gets there by moving through the "
                    "wall in one step: reduce the time step or the speed)", WallSideWarning)
        return True

    @staticmethod
    def _friction(k, w, wl, idx, a, vr, vn, load, omega, dt, hist, new, update, fw, c, T):
        """Tangential force, torques (and rolling and twisting torques) of wall k's
        contacts idx (adds to fw[c], T); returns a _WallFriction."""
        m = idx.size
        nrm = np.zeros((m, 3))
        nrm[:, w.axis] = w.sign
        wi = omega[idx]
        # slip velocity at the contact point, as contact_slip_velocity():
        # v_r + vn n + n x (a_i w_i); the wall has no angular velocity
        vt = vr + vn[:, None] * nrm + cross_rows(nrm, a[:, None] * wi)
        res = law.tangential_force(wl.tang, nrm, vt, hist.xi[k, idx], load, dt, update)
        if update:
            new.xi[k, idx] = res.xi
        fw[c] += res.force
        T[idx] -= a[:, None] * cross_rows(nrm, res.force)
        energy, limits = res.energy, {}
        if wl.roll is not None or wl.twist is not None:
            # arm a' = a12 / 2 = a for a plane; w = w_i minus the plane's 0
            rt = law.resistance_torques(
                wl.roll, wl.twist, nrm, wi, a, None if wl.roll is None else hist.xi_r[k, idx],
                None if wl.twist is None else hist.xi_o[k, idx], load, dt, update)
            T[idx] += rt.torque
            energy = energy + rt.energy
            if rt.rolling is not None:
                limits["roll"] = rt.rolling.slip
                if update:
                    new.xi_r[k, idx] = rt.rolling.xi
            if rt.twisting is not None:
                limits["twist"] = rt.twisting.slip
                if update:
                    new.xi_o[k, idx] = rt.twisting.xi
        return _WallFriction(res.force, res.slip, energy, limits)


class _WallFriction(NamedTuple):
    """Friction results of one wall's contacts (internal)."""

    force: np.ndarray        # (m, 3) tangential force on the grains
    slip: np.ndarray         # (m,) f_t on the Coulomb limit
    energy: np.ndarray       # (m,) spring energies (tangential, rolling, twisting)
    limits: dict             # "roll", "twist": (m,) bool, f_r / f_o on its limit
