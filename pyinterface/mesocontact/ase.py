"""An ASE calculator for the adhesive elasto-plastic contact law (``gran/luding``).

:class:`LudingCalculator` gives ASE (``ase.Atoms``, ``ase.md``, ``ase.optimize``)
the forces of ``pair_style gran/luding``, computed either by the NumPy
reference (:meth:`mesocontact.engines.reference.ReferenceEngine.evaluate`) or by a
persistent in-process LAMMPS instance running the pair style itself.
"""

from __future__ import annotations

import os
import tempfile
from typing import NamedTuple

import numpy as np
from ase import units as _u
from ase.calculators.calculator import Calculator, all_changes, compare_atoms

from .engines.threads import thread_count
from .params import Params
from .timestep import check_time_step, grain_contacts, time_step_limits, warn_once

__all__ = ["LudingCalculator"]

BACKENDS = ("reference", "lammps")
UNITS = ("si", "ase")

# SI value = calculator value * factor (units="ase": Angstrom, amu, eV, ASE time)
_ASE_TO_SI = dict(length=1.0 / _u.m, mass=1.0 / _u.kg, energy=1.0 / _u.J,
                  time=1.0 / _u.second)


class _State(NamedTuple):
    """One configuration in SI units, as the backends take it."""

    x: np.ndarray            # (N, 3) positions, m
    v: np.ndarray            # (N, 3) velocities, m/s
    omega: np.ndarray        # (N, 3) angular velocities, 1/s
    radius: np.ndarray       # (N,) m
    mass: np.ndarray         # (N,) kg
    pbc: tuple               # 3 bools
    length: np.ndarray       # (3,) periodic box lengths (0 on open axes), m


class LudingCalculator(Calculator):
    r"""Forces and energy of the adhesive elasto-plastic contact law of Singh,
    Magnanimo & Luding (``pair_style gran/luding``) for an ``ase.Atoms`` of spheres.

    The law (``docs/model.md`` secs. 1, 4-7). For two spheres i, j
    with radii a_i, a_j, overlap ``delta = a_i + a_j - |r_i - r_j|``, normal
    ``n = (r_i - r_j)/|r_i - r_j|``, approach speed ``vn = -(v_i - v_j) . n``
    and reduced radius ``a12 = 2 a_i a_j/(a_i + a_j)``, the force on i is
    ``F_i = f n`` (``-f n`` on j), with the normal force (repulsive > 0)

    ``f = f_hys + f_adh + f_visc``.

    Hysteretic contact force, ``delta > 0``, from the history overlap ``dmax``:

    1. loading: ``dmax = max(dmax, delta)``;
    2. ``d = min(dmax, delta_p)``, ``s = d/delta_p`` (``sqrt(d/delta_p)`` with
       ``unloading="sqrt"``), ``k2 = k1 + (kp - k1) s``,
       ``delta0 = (1 - k1/k2) d``, where ``delta_p0 = phi_f a12`` (eq. 12) and
       ``delta_p = kp/(kp - k1) delta_p0`` (eq. 11);
    3. ``f_hys = k2 (delta - delta0)`` (``= k1 delta`` on first loading,
       ``kp (delta - delta_p0)`` beyond ``delta_p``);
    4. tensile limit: if ``f_hys < -kc delta`` then ``f_hys = -kc delta`` and
       ``dmax`` is lowered until ``delta_min(dmax) = (k2 - k1)/(k2 + kc) dmax``
       (eq. 9) equals ``delta``;
    5. ``delta <= 0``: ``f_hys = 0`` and ``dmax = 0``.

    Non-contact adhesion (``adhesion="reversible"|"jumpin"``, range
    ``delta_a = -fa/kca``): ``f_adh = -fa`` for ``delta > 0``,
    ``-fa - kca delta`` for ``delta_a < delta <= 0`` (for jump-in only once
    the pair has touched), 0 beyond. Viscous damping:
    ``f_visc = gamma_n vn`` for ``delta > 0`` (not clipped).

    Energy (``get_potential_energy``, equal to LAMMPS ``thermo pe``): the
    energy the state could give back, ``sum 0.5 k2 (delta - delta0)^2`` over
    contacts plus the adhesion potential ``U(delta) = -fa (delta - delta_a)
    - kca (delta^2 - delta_a^2)/2`` (``delta_a < delta <= 0``), ``U(0) - fa
    delta`` (``delta > 0``).

    Friction (when ``params`` has ``kt, mu, gamma_t``, LAMMPS ``pair_coeff
    ... tangential``): a tangential spring ``xi`` per contact, advanced
    ``xi += v_t dt`` in each committed evaluation (``dt`` below) and kept in
    the tangent plane, gives ``f_t = -(kt xi + gamma_t v_t)``, capped at
    ``mu (f_hys + kc delta)`` (sliding), with ``v_t`` the tangential velocity
    of i relative to j at the contact point (it includes ``n x (a_i w_i + a_j
    w_j)``); it adds ``f_t`` to i (``-f_t`` to j), torques ``-a_i n x f_t``
    and ``-a_j n x f_t``, and ``0.5 kt |xi|^2`` to the energy. The angular
    velocities are read from ``atoms.arrays["omega"]`` (zero if absent) and
    the torques are the ``"torques"`` property (``get_torques()``). **ASE's
    integrators do not integrate rotation**: omega stays what you set.

    Rolling and twisting resistance (``params`` with ``kr, mu_r, gamma_r``
    and/or ``ko, mu_o, gamma_o``, LAMMPS ``pair_coeff ... rolling ...
    twisting ...``, docs/model.md sec. 12), with friction only: with the arm
    ``a' = a_i a_j/(a_i + a_j)`` and ``w = w_i - w_j``, a rolling spring
    ``xi_r`` advanced by ``v_r dt = a' (w x n) dt`` and kept in the tangent
    plane gives ``f_r = -(kr xi_r + gamma_r v_r)``, ``|f_r| <= mu_r (f_hys +
    kc delta)``, and a twisting spring ``xi_o`` advanced by ``a' (n . w) dt``
    gives ``f_o = -(ko xi_o + gamma_o v_o)``, ``|f_o| <= mu_o (f_hys + kc
    delta)``; the torques ``a' n x f_r + a' f_o n`` on i (their negative on
    j, no force) join the ``"torques"``, ``0.5 kr |xi_r|^2 + 0.5 ko xi_o^2``
    the energy. The springs are part of the committed history.

    Parameters
    ----------
    params : Params
        Contact parameters, always in SI (N/m, kg/s, N, ...), whatever ``units``.
    units : {"si", "ase"}
        ``"si"``: every number of the Atoms is SI (positions and radii m,
        masses kg, momenta kg m/s, omega 1/s); energy is returned in J,
        forces in N, torques in N m, and ASE dynamics take the time step in
        seconds as a plain number (``VelocityVerlet(atoms, timestep=1e-6)``).
        ``"ase"``: ASE units (Angstrom, amu, ASE time, eV); converted to SI for
        the law and back (eV, eV/Angstrom, eV).
    backend : {"reference", "lammps"}
        ``"reference"``: :meth:`mesocontact.engines.reference.ReferenceEngine.evaluate`
        (NumPy). ``"lammps"``: a persistent LAMMPS instance with
        ``pair_style gran/luding`` and no time-integration fix.
    dt : float, optional
        Time step in the calculator's time unit; needed (only) with friction,
        for the spring increment ``v_t dt``. Use the time step of your dynamics.
        When given it is checked at the first evaluation and whenever the
        radii, masses or cell change (docs/model.md sec. 14.4; mr of the two
        lightest Atoms):
        a :class:`~mesocontact.timestep.TimestepWarning` above 1/20 of the
        shortest contact time, a ValueError at or beyond the stability limit
        of velocity Verlet. The calculator cannot see the step of an ASE
        dynamics it is not told: give ``dt`` to have it checked.
    velocity_changes : {"recompute", "cached"}
        What a change of the momenta (or of omega) at unchanged positions does
        when the law reads velocities (damping ``gamma_n`` or ``gamma_t`` > 0).
        ``"cached"`` (default): ASE's own rule (momenta are not in
        ``ase.calculators.calculator.all_changes``): results stay cached until
        the positions change; after setting velocities by hand at unchanged
        positions, call ``atoms.calc.reset()`` to get the new damping force.
        ``"recompute"``: a change of momenta is a change of state; the next
        property request re-evaluates (setup-like, see below), so the damping
        force always belongs to the velocities the Atoms hold. Only ``"cached"`` makes
        ``ase.md.verlet.VelocityVerlet`` replay LAMMPS ``fix nve/sphere`` step
        for step with damping: ASE re-reads the forces after the final half
        kick (``MolecularDynamics._refresh_properties``) and kicks the next step
        with them, so with ``"recompute"`` the first half kick sees the damping
        at ``v_n`` instead of LAMMPS's ``F(x_n, v_{n-1/2})`` (and each step
        costs two evaluations). Without velocity-dependent terms both are the
        same.
    skin : float, optional
        LAMMPS neighbour skin in the calculator's length unit (performance
        only); default 0.1 times the median radius.
    log : str, optional
        LAMMPS log file (backend ``"lammps"``); default none.
    threads : int
        OpenMP threads of the LAMMPS instance (backend ``"lammps"``,
        ``pair_style gran/luding/omp``); default 1: a calculator is mostly
        called for a few grains, where starting threads every evaluation
        costs more than the contacts (:mod:`mesocontact.engines.threads`).

    Notes
    -----
    Atoms: per-atom radii from ``atoms.arrays["radius"]`` (``atoms.set_array
    ("radius", a)``), masses from ``atoms.get_masses()`` (set them: the default
    atomic masses mean nothing here; the law itself does not read masses),
    velocities from the momenta. Cells: non-periodic axes need no cell;
    periodic ones need an orthorhombic cell (minimum image, the box is
    ``[0, L)``) longer than twice the largest cutoff ``a_i + a_j + |delta_a|``.

    History and ASE's caching. The calculator keeps the contact history
    (``dmax``, jump-in ``touched``, friction, rolling and twisting springs) per pair of atom
    **indices** (they are the atom IDs; reordering atoms scrambles it). It is
    committed once per configuration:

    * the first evaluation at a new set of positions (different, exactly,
      from the last committed ones) is a *real step*: the history is advanced
      from the previous configuration (LAMMPS: scatter x and v, ``run 1 pre no
      post no`` without an integrator);
    * further evaluations at the same positions (other momenta or omega,
      radii, masses, cell, or after ``calc.reset()``) are *setup-like*: they
      read the committed history without advancing it (LAMMPS: scatter v,
      ``run 0 post no``), exactly what LAMMPS's setup would compute.

    ASE only calls ``calculate`` when :meth:`check_state` reports a change,
    so repeated ``get_forces()`` calls return the cached results and never
    advance the history. ``check_state`` here compares exactly (tolerance 0,
    not ASE's absolute 1e-15, which is not small against SI positions) the
    positions, cell and pbc, and also the radii, the masses, and (see
    ``velocity_changes``) the momenta and omega. A change of the number of
    atoms or of pbc starts afresh with an empty history, as does
    :meth:`reset_history` (its next evaluation is a real step from an empty
    history).

    Examples
    --------
    >>> atoms.set_array("radius", np.full(len(atoms), 1.1e-3))
    >>> atoms.set_masses(np.full(len(atoms), 1.1e-5))
    >>> atoms.calc = LudingCalculator(Params.reference(damping=5e-3))
    >>> VelocityVerlet(atoms, timestep=5e-6).run(1000)        # SI seconds
    """

    implemented_properties = ["energy", "free_energy", "forces"]
    nolabel = True

    def __init__(self, params, units="si", backend="reference", *, dt=None,
                 velocity_changes="cached", skin=None, log=None, threads=1, **kwargs):
        super().__init__(**kwargs)
        if not isinstance(params, Params):
            raise ValueError(f"params: expected a mesocontact.Params, got {type(params).__name__}")
        if units not in UNITS:
            raise ValueError(f"units ({units!r}) must be one of {', '.join(UNITS)}")
        if backend not in BACKENDS:
            raise ValueError(f"backend ({backend!r}) must be one of {', '.join(BACKENDS)}")
        if velocity_changes not in ("recompute", "cached"):
            raise ValueError(
                f"velocity_changes ({velocity_changes!r}) must be 'recompute' or 'cached'")
        self.params = params
        self.units = units
        self.backend = backend
        self.friction = getattr(params, "kt", None) is not None
        self._si = dict.fromkeys(_ASE_TO_SI, 1.0) if units == "si" else dict(_ASE_TO_SI)
        if self.friction:
            if dt is None or not (np.isfinite(dt) and dt > 0.0):
                raise ValueError(f"dt ({dt!r}): friction needs the time step (> 0) of the "
                                 "dynamics for the tangential spring increment v_t dt")
            self.implemented_properties = self.implemented_properties + ["torques"]
        if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float, np.number))
                               or not (np.isfinite(dt) and dt > 0.0)):
            raise ValueError(f"dt ({dt!r}) must be a finite time step > 0")
        self.dt = None if dt is None else float(dt)
        velocity_law = params.damping > 0.0 or (self.friction and any(
            g is not None and g > 0.0 for g in (params.gamma_t, params.gamma_r, params.gamma_o)))
        self._watched = ["radius", "masses"]
        if velocity_law and velocity_changes == "recompute":
            self._watched += ["momenta", "omega"]
        self.velocity_changes = velocity_changes
        self.skin = skin
        self.log = log
        self.threads = thread_count(threads)
        self._engine = None          # backend object, built at the first evaluation
        self._dt_warned = False      # the time-step guard warned about dt
        self._committed = None       # positions of the last real step
        self.ncommits = 0            # real steps (history commits) since the last reset

    # ---------------------------------------------------------------- ASE API
    def calculate(self, atoms=None, properties=("energy",), system_changes=all_changes):
        super().calculate(atoms, properties, system_changes)
        st = self._state(self.atoms)
        self._prepare(st)
        commit = self._committed is None or not np.array_equal(self.atoms.positions,
                                                               self._committed)
        forces, energy, torques = self._engine.evaluate(st, update=commit)
        if commit:
            self._committed = self.atoms.positions.copy()
            self.ncommits += 1
        si = self._si
        e = energy / si["energy"]
        self.results = {"energy": e, "free_energy": e,
                        "forces": forces * (si["length"] / si["energy"])}
        if self.friction:
            self.results["torques"] = torques / si["energy"]

    def check_state(self, atoms, tol=0.0):
        """Exact comparison of positions, cell, pbc, radii, masses (and momenta, omega)."""
        changes = compare_atoms(self.atoms, atoms, tol=tol,
                                excluded_properties=set(self.ignored_changes))
        if self.atoms is None:
            return changes
        for name in self._watched:
            a, b = self.atoms.arrays.get(name), atoms.arrays.get(name)
            if name == "masses":
                a, b = self.atoms.get_masses(), atoms.get_masses()
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                changes.append(name)
        return changes

    def get_torques(self, atoms=None):
        """Torques on the atoms (friction only): N m (``"si"``) or eV (``"ase"``)."""
        return self.get_property("torques", atoms)

    # ---------------------------------------------------------------- history
    def reset_history(self):
        """Forget all contact history; the next evaluation is a real step from none.

        Also clears ASE's cached results (and, with LAMMPS, closes the instance;
        a fresh one starts at the next evaluation).
        """
        if self._engine is not None:
            self._engine.close()
        self._engine = None
        self._committed = None
        self.ncommits = 0
        self.reset()

    @property
    def history(self):
        """``{(i, j): dmax}`` (atom indices i < j, calculator length unit), non-zero only.

        Reference backend: the stored history. LAMMPS: what ``compute
        pair/local p2`` (``single()``) reports for the last evaluated state,
        i.e. the dmax a real step would write there. That is the stored value
        (the law is idempotent at fixed overlaps: the last evaluated positions
        are the committed ones), unless radii or the cell changed since the
        last commit (then the stored value is still used by the forces, but
        not shown).
        """
        if self._engine is None:
            return {}
        return {k: d / self._si["length"] for k, d in self._engine.history().items()}

    def close(self):
        """Close the LAMMPS instance (if any); the history is kept only in it."""
        self.reset_history()

    def __del__(self):
        try:
            if self._engine is not None:
                self._engine.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    # ------------------------------------------------------------- internals
    def _state(self, atoms):
        n = len(atoms)
        si = self._si
        if "radius" not in atoms.arrays:
            raise ValueError("LudingCalculator: atoms.arrays['radius'] is missing; set the "
                             "grain radii with atoms.set_array('radius', radii)")
        radius = np.array(atoms.arrays["radius"], dtype=float)
        if radius.shape != (n,) or not np.all(np.isfinite(radius)) or not np.all(radius > 0.0):
            raise ValueError("LudingCalculator: atoms.arrays['radius'] must hold one finite "
                             f"radius > 0 per atom (shape ({n},)), got {radius!r}")
        mass = atoms.get_masses()
        if not (np.all(np.isfinite(mass)) and np.all(mass > 0.0)):
            raise ValueError("LudingCalculator: all masses must be finite and > 0 "
                             "(atoms.set_masses)")
        omega = np.zeros((n, 3))
        if "omega" in atoms.arrays:
            omega = np.array(atoms.arrays["omega"], dtype=float)
            if omega.shape != (n, 3) or not np.all(np.isfinite(omega)):
                raise ValueError(f"LudingCalculator: atoms.arrays['omega'] must be finite, "
                                 f"shape ({n}, 3), got shape {omega.shape}")
        pbc = tuple(bool(p) for p in atoms.pbc)
        length = np.zeros(3)
        if any(pbc):
            cell = atoms.cell
            if not cell.orthorhombic:
                raise ValueError(
                    "LudingCalculator: periodic cells must be orthorhombic (cell vectors "
                    f"along x, y, z), got cell {np.asarray(cell).tolist()}")
            lengths = cell.lengths()
            for k in range(3):
                if pbc[k]:
                    if not lengths[k] > 0.0:
                        raise ValueError(f"LudingCalculator: axis {'xyz'[k]} is periodic but "
                                         "its cell length is 0")
                    length[k] = lengths[k] * si["length"]
        st = _State(x=atoms.positions * si["length"],
                    v=atoms.get_velocities() * (si["length"] / si["time"]),
                    omega=omega / si["time"], radius=radius * si["length"],
                    mass=mass * si["mass"], pbc=pbc, length=length)
        if any(pbc):
            big = np.sort(st.radius)[-2:].sum() if n > 1 else 2.0 * st.radius.max()
            cut = big - self.params.delta_a
            short = [k for k in range(3) if pbc[k] and not length[k] > 2.0 * cut]
            if short:
                k = short[0]
                raise ValueError(
                    f"LudingCalculator: periodic cell length along {'xyz'[k]} "
                    f"({length[k] / si['length']:g}) must exceed twice the largest cutoff "
                    f"a_i + a_j + |delta_a| ({cut / si['length']:g}) for the minimum image")
        return st

    def _prepare(self, st):
        """(Re)build the backend when the system changed; carry static updates.

        The time step is checked whenever the backend is built or the
        radii, masses or cell change (the reference engine, rebuilt then,
        checks it too: one warning, :func:`~mesocontact.timestep.warn_once`)."""
        eng = self._engine
        if eng is not None and (eng.n != len(st.x) or eng.pbc != st.pbc):
            eng.close()              # a new system: start afresh, empty history
            eng = self._engine = None
            self.ncommits = 0
        with warn_once():
            dt = None if self.dt is None else self.dt * self._si["time"]
            if eng is None or _static_changed(eng.static, st):
                self._dt_warned = dt is not None and check_time_step(
                    dt, _contacts(self.params, st), where="LudingCalculator")
            if eng is None:
                skin = None if self.skin is None else self.skin * self._si["length"]
                if self.backend == "reference":
                    self._engine = _ReferenceBackend(self.params, st, dt, skin=skin,
                                                     log=self.log, dt_warned=self._dt_warned)
                else:
                    self._engine = _LammpsBackend(self.params, st, dt, skin=skin, log=self.log,
                                                  dt_warned=self._dt_warned,
                                                  threads=self.threads)
                self._committed = None
            else:
                eng.update_static(st, dt_warned=self._dt_warned)


# ----------------------------------------------------------------- backends
def _contacts(params, st):
    """The contacts of the Atoms for the time-step check: one type, none frozen."""
    return grain_contacts({(1, 1): params}, np.ones(len(st.mass), np.int64), st.mass)


def _safe_dt(params, st):
    """The recommended step of the Atoms (1/50 of the shortest contact time), for a
    backend that needs some dt when the calculator was given none."""
    lim = time_step_limits(_contacts(params, st))
    return lim.recommended_dt if lim is not None else params.recommended_dt(float(st.mass.min()))


def _static_changed(old, st):
    return (old is None or not np.array_equal(old.radius, st.radius)
            or not np.array_equal(old.mass, st.mass)
            or not np.array_equal(old.length, st.length))


class _ReferenceBackend:
    """:meth:`ReferenceEngine.evaluate` with the history kept here (by atom ID)."""

    def __init__(self, params, st, dt, *, skin=None, log=None, dt_warned=False):
        self.params, self.dt = params, dt
        self.n, self.pbc = len(st.x), st.pbc
        self.dmax = {}               # {(id_i, id_j): (dmax, touched)}
        self.xi = {}                 # {(id_i, id_j): spring seen from id_i}
        self.roll, self.twist = {}, {}   # rolling and twisting springs (either orientation)
        self.static = None
        self.update_static(st)

    def update_static(self, st, dt_warned=False):
        if not _static_changed(self.static, st):
            return
        from .engines.reference import ReferenceEngine  # noqa: PLC0415

        box = [(0.0, st.length[k]) if st.pbc[k] else None for k in range(3)]
        # without a dt (no friction) the engine's dt is never used: any stable one will do
        dt = self.dt if self.dt is not None else _safe_dt(self.params, st)
        self.engine = ReferenceEngine(st.x, st.v, st.radius, st.mass, self.params,
                                      dt, box=box if any(st.pbc) else None, skin=0.0)
        self.static = st

    def evaluate(self, st, update):
        fric = self.engine._friction
        kw = dict(omega=st.omega, xi=self.xi, roll=self.roll, twist=self.twist) if fric else {}
        ev = self.engine.evaluate(st.x, st.v, self.dmax, update, **kw)
        if update:
            self.dmax = ev.history_new
            if fric:
                self.xi, self.roll, self.twist = ev.xi_new, ev.roll_new, ev.twist_new
        return ev.forces, ev.pe, ev.torques

    def history(self):
        return {(a - 1, b - 1): d for (a, b), (d, _t) in self.dmax.items() if d != 0.0}

    def close(self):
        pass


class _LammpsBackend:
    """A persistent LAMMPS instance: atoms by ID (index + 1), no integrator fix."""

    def __init__(self, params, st, dt, *, skin=None, log=None, dt_warned=False, threads=1):
        from .engines.lammps import LogForwarder, open_lammps  # noqa: PLC0415 - lammps on use

        self.params, self.n, self.pbc = params, len(st.x), st.pbc
        n = self.n
        rmax, reach = float(st.radius.max()), -params.delta_a
        skin = 0.1 * float(np.median(st.radius)) if skin is None else float(skin)
        if dt is None:
            dt = _safe_dt(params, st)
        self._length = st.length.copy()
        x = self._wrap(st.x)
        lo, hi = x.min(axis=0), x.max(axis=0)
        pad = 2.0 * rmax + reach + skin
        region = []
        for k in range(3):
            a, b = (0.0, st.length[k]) if st.pbc[k] else (lo[k] - pad, hi[k] + pad)
            region += [repr(float(a)), repr(float(b))]
        # LAMMPS's warnings reach Python (LammpsWarning) through a log file
        self._tmp = tempfile.TemporaryDirectory(prefix="mesocontact-ase-")
        path = log or os.path.join(self._tmp.name, "log.lammps")
        self.lmp = open_lammps(log=path, threads=threads)
        # no integrator fix on purpose: the calculator only evaluates forces
        self._warnings = LogForwarder(self.lmp, path, timestep_warned=dt_warned,
                                      expected=("No fixes with time integration, atoms won't move",))
        try:
            self.lmp.commands_list([
                "units si", "atom_style sphere", "atom_modify map array", "dimension 3",
                "boundary " + " ".join("p" if p else "m" for p in st.pbc),
                "comm_modify vel yes",
                "region mc_box block " + " ".join(region) + " units box",
                "create_box 1 mc_box",
            ])
            made = self.lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, x.ravel().tolist(),
                                         st.v.ravel().tolist(), shrinkexceed=True)
            if made != n or self.lmp.get_natoms() != n:
                raise RuntimeError(f"LudingCalculator: LAMMPS created {made} of {n} atoms")
            self.lmp.commands_list([
                f"neighbor {skin!r} bin", "neigh_modify every 1 delay 0 check yes",
                "pair_style gran/luding", f"pair_coeff * * {params.pair_coeff()}",
                f"timestep {float(dt)!r}",
                "compute mc_pl all pair/local p2",
                "compute mc_pp all property/local patom1 patom2",
            ])
        except Exception:
            self._warnings.forward()
            self.lmp.close()
            self._tmp.cleanup()
            raise
        self.static = None
        self.update_static(st, dt_warned=dt_warned)

    def _wrap(self, x):
        x = np.array(x, dtype=float)
        for k in range(3):
            if self.pbc[k]:
                L = self._length[k]
                x[:, k] = np.mod(x[:, k], L)
                x[:, k] = np.where(x[:, k] >= L, 0.0, x[:, k])
        return x

    def _scatter(self, name, a):
        data = np.ascontiguousarray(a, dtype=float).ravel()
        self.lmp.scatter_atoms(name, 1, 1 if data.size == self.n else 3,
                               np.ctypeslib.as_ctypes(data))

    def _gather(self, name):
        return np.ctypeslib.as_array(self.lmp.gather_atoms(name, 1, 3)).reshape(self.n, 3).copy()

    def update_static(self, st, dt_warned=False):
        if not _static_changed(self.static, st):
            return
        self._warnings.timestep_warned = dt_warned
        if self.static is not None and not np.array_equal(self.static.length, st.length):
            self._length = st.length.copy()
            axes = [f"{'xyz'[k]} final 0 {float(st.length[k])!r}" for k in range(3) if st.pbc[k]]
            self.lmp.command("change_box all " + " ".join(axes) + " units box")
        self._scatter("radius", st.radius)
        self._scatter("rmass", st.mass)
        self.static = st
        self._need_setup = True      # new radii or box: LAMMPS must re-init

    def evaluate(self, st, update):
        self._scatter("x", self._wrap(st.x))
        self._scatter("v", st.v)
        self._scatter("omega", st.omega)
        try:
            if update:
                if self._need_setup:
                    self.lmp.command("run 0 post no")
                self.lmp.command("run 1 pre no post no")   # a real step: history advanced
            else:
                self.lmp.command("run 0 post no")          # setup: history read, not written
        finally:
            self._warnings.forward()
        self._need_setup = False
        torques = self._gather("torque") if getattr(self.params, "kt", None) is not None \
            else None
        return self._gather("f"), float(self.lmp.get_thermo("pe")), torques

    def history(self):
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR  # noqa: PLC0415

        ids = self.lmp.numpy.extract_compute("mc_pp", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        dmax = self.lmp.numpy.extract_compute("mc_pl", LMP_STYLE_LOCAL, LMP_TYPE_VECTOR)
        if ids is None or dmax is None or len(np.atleast_1d(dmax)) == 0:
            return {}
        ids = np.asarray(ids, dtype=np.int64).reshape(-1, 2)
        out = {}
        for (a, b), d in zip(ids, np.atleast_1d(dmax)):
            if d != 0.0:
                out[(int(min(a, b)) - 1, int(max(a, b)) - 1)] = float(d)
        return out

    def close(self):
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
            self._tmp.cleanup()
