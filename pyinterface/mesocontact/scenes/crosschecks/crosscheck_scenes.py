"""The crosscheck's scenes and their LAMMPS run, dumped at every step at full precision.

A :class:`Scene` is the initial state and the parameters (SI units) that LAMMPS
and the reference engine both start from: :func:`packing_scene` (an agitated,
sticky, periodic packing of two species), :func:`impact_scene` (two grains
head-on) or :func:`box_scene` (grains between plane walls under a moving lid,
with gravity); what they are built to exercise is told in
:mod:`mesocontact.scenes.crosscheck`, which compares the engines.
:func:`_run_lammps` writes the scene as a data file, runs it in LAMMPS in a single
``run S`` and reads back the per-step dumps (``%.17g`` round-trips a double):
per atom ``x v f`` (with friction ``omega`` and torque too; with walls each
wall fix's ``contacts`` array), per pair the ``compute pair/local p1 p2 p3 p4``
values (with rolling or twisting resistance also ``p11 p12 p13 p14``, their
torques on the first atom) with ``property/local patom1 patom2``, and with walls each wall fix's
global vector and energy (``fix print``).  The fixes are defined in the order in
which the reference engine applies them: walls, then gravity, then freeze.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ...engines.walls import PlaneWall
from ...params import Params, reduced_mass, reduced_radius, sphere_mass
from ...timestep import grain_contacts

__all__ = ["Scene", "box_params", "box_scene", "packing_params", "packing_scene",
           "impact_params", "impact_scene"]


# ----------------------------------------------------------------------------- scenes
@dataclass
class Scene:
    """Initial state and parameters shared by both engines (SI units).

    ``params`` maps type pairs to :class:`Params` (unset I != J pairs are mixed
    by both engines); ``box`` is ``(lo, hi)`` per axis and ``periodic`` says which
    axes wrap (non-periodic axes are shrink-wrapped in LAMMPS, open in the
    reference).  ``walls`` are :class:`PlaneWall` (LAMMPS ``fix
    wall/gran/luding``, one fix per wall, in this order), ``gravity`` an
    acceleration vector (``fix gravity``) or None.
    """

    name: str
    ids: np.ndarray
    types: np.ndarray
    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    density: np.ndarray
    params: dict
    dt: float
    box: np.ndarray
    periodic: tuple
    frozen: np.ndarray
    skin: float
    info: dict = field(default_factory=dict)
    omega: np.ndarray | None = None     # initial angular velocities (None: at rest)
    walls: tuple = ()
    gravity: np.ndarray | None = None

    @property
    def n(self):
        return len(self.ids)

    @property
    def friction(self):
        """True when some type pair or wall has tangential friction (then rotation is compared)."""
        return (any(p.tangential is not None for p in self.params.values())
                or any(w.friction for w in self.walls))

    @property
    def resistance(self):
        """True when some type pair has rolling or twisting resistance (then pair/local's
        p11-p14 are dumped and compared)."""
        return any(p.kr is not None or p.ko is not None for p in self.params.values())

    def pair_params(self, ti, tj):
        """Parameters of type pair (ti, tj), mixed if not set (docs/model.md sec. 2.2)."""
        key = (min(ti, tj), max(ti, tj))
        if key in self.params:
            return self.params[key]
        return self.params[ti, ti].mixed(self.params[tj, tj])

    def contacts(self):
        """The contacts of the scene, for the time-step check: the lightest grains of
        each type pair and on each wall, as LAMMPS checks them (docs/model.md sec. 14.1)."""
        ut = [int(t) for t in np.unique(self.types)]
        pairs = {(a, b): self.pair_params(a, b) for a in ut for b in ut if a <= b}
        return grain_contacts(pairs, self.types, sphere_mass(self.radius, self.density),
                              self.frozen, [w.params for w in self.walls])


def _lightest_pair_dt(params, types, radius, density):
    """min over type pairs of Params.recommended_dt(mr of the two lightest grains)."""
    dt = math.inf
    ut = np.unique(types)
    mmin = {int(t): float(sphere_mass(radius[types == t], density[types == t]).min()) for t in ut}
    for a in ut:
        for b in ut:
            if b < a:
                continue
            p = params.get((int(a), int(b))) or params[int(a), int(a)].mixed(params[int(b), int(b)])
            dt = min(dt, p.recommended_dt(reduced_mass(mmin[int(a)], mmin[int(b)])))
    return dt


# rolling and twisting resistance of the two species (docs/model.md sec. 12): soft
# enough that contacts both hold and roll (twist) on the limit; the 1-2 pair mixes
# (type 2's gamma_o = 0 mixes to 0: the harmonic rule)
_RESISTANCE = ({1: dict(kr=20.0, mu_r=0.1, gamma_r=5e-4, ko=10.0, mu_o=0.05, gamma_o=2e-4),
                2: dict(kr=30.0, mu_r=0.06, gamma_r=2e-4, ko=15.0, mu_o=0.08, gamma_o=0.0)})


def packing_params(unloading="linear", friction=False, rolling=False):
    """The two grain species of the packing scene (reversible adhesion, damping, kc > 0).

    Type 1 is the paper's reference set (k1 = 100, kp = 500, kc = 100 N/m,
    phi_f = 0.05) with gamma_n = 5e-3 kg/s; type 2 is stiffer and less plastic.
    The non-contact adhesion is made much wider than the paper's (fa = 1e-4 N,
    kca = 10 N/m: |delta_a| = 1e-5 m, 15% of delta_p) so that separating pairs
    spend several steps on that branch.  ``friction``: tangential springs too
    (type 1: kt = 40 N/m, mu = 0.4, gamma_t = 2e-3 kg/s; type 2: 60, 0.25,
    1e-3; the 1-2 pair mixed), soft enough that contacts both stick and slide.
    ``rolling``: rolling and twisting resistance too (with friction; type 1:
    kr = 20 N/m, mu_r = 0.1, gamma_r = 5e-4 kg/s, ko = 10 N/m, mu_o = 0.05,
    gamma_o = 2e-4 kg/s; type 2: 30, 0.06, 2e-4, 15, 0.08, 0), soft enough
    that contacts both hold and sit on each limit.
    """
    if rolling and not friction:
        raise ValueError("rolling=True needs friction=True (rolling and twisting resistance "
                         "act with tangential friction)")
    t1 = dict(kt=40.0, mu=0.4, gamma_t=2e-3, **(_RESISTANCE[1] if rolling else {})) \
        if friction else {}
    t2 = dict(kt=60.0, mu=0.25, gamma_t=1e-3, **(_RESISTANCE[2] if rolling else {})) \
        if friction else {}
    p1 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3, unloading=unloading,
                adhesion="reversible", fa=1e-4, kca=10.0, **t1)
    p2 = Params(k1=150.0, kp=600.0, kc=80.0, phi_f=0.04, damping=4e-3, unloading=unloading,
                adhesion="reversible", fa=2e-4, kca=12.0, **t2)
    return {(1, 1): p1, (2, 2): p2}


def _lattice_grains(n, rng):
    """n grains of two species on random sites of an m^3 simple cubic lattice.

    Spacing 2 a0 (a0 = 1 mm), m = ceil(n^(1/3)) >= 3, 30% of type 2, jitter
    0.01 a0, density 2000 kg/m^3.  Returns a0, m, types, radius, x, density.
    """
    a0 = 1.0e-3
    m = max(3, int(math.ceil(n ** (1.0 / 3.0) - 1e-9)))
    spacing = 2.0 * a0
    sites = np.array([(i, j, k) for i in range(m) for j in range(m) for k in range(m)], float)
    sites = sites[rng.permutation(len(sites))[:n]]
    sites = sites[np.lexsort(sites.T[::-1])]
    types = np.where(rng.random(n) < 0.3, 2, 1).astype(np.int64)
    # type 1: a in [0.975, 1.025] a0 (1-1 overlaps up to ~delta_p at the start);
    # type 2: smaller, a in [0.85, 0.95] a0 (gaps closed by the agitation)
    radius = np.where(types == 1, a0 * rng.uniform(0.975, 1.025, n), a0 * rng.uniform(0.85, 0.95, n))
    x = (sites + 0.5) * spacing + rng.uniform(-0.01, 0.01, (n, 3)) * a0
    return a0, m, types, radius, x, np.full(n, 2000.0)


def packing_scene(n=300, seed=1, *, agitation=2.0, dt_factor=1.0, unloading="linear",
                  friction=False, rolling=False):
    """A touching, agitated, periodic packing of two species (see crosscheck).

    Parameters
    ----------
    n : int
        Number of grains (>= 8); they occupy n random sites of an m^3 simple cubic
        lattice, m = ceil(n^(1/3)) (>= 3).
    seed : int
        Seed of radii, types, jitter and velocities.
    agitation : float
        Rms speed of the grains in units of the plastic limit velocity v_p of two
        type-1 grains of mean size.
    dt_factor : float
        dt = dt_factor * the smallest Params.recommended_dt over the type pairs,
        with the reduced mass of the two lightest grains of the types.
    friction : bool
        Tangential friction (:func:`packing_params`); the grains then also spin,
        rms angular speed ``agitation v_p / a0`` per axis.
    rolling : bool
        Rolling and twisting resistance too (implies ``friction``).
    """
    n = int(n)
    if n < 8:
        raise ValueError(f"n ({n}) must be >= 8 for the packing scene")
    rng = np.random.default_rng(seed)
    friction = friction or rolling
    params = packing_params(unloading, friction, rolling)
    a0, m, types, radius, x, density = _lattice_grains(n, rng)
    spacing = 2.0 * a0
    mass = sphere_mass(radius, density)
    mr0 = 0.5 * sphere_mass(a0, 2000.0)
    vp = params[1, 1].v_p(mr0, a0)
    v = rng.normal(0.0, agitation * vp / math.sqrt(3.0), (n, 3))
    v -= (mass[:, None] * v).sum(0) / mass.sum()          # no net momentum
    # drawn last, so that the frictionless scene of a seed stays what it was
    omega = rng.normal(0.0, agitation * vp / a0, (n, 3)) if friction else None
    dt = dt_factor * _lightest_pair_dt(params, types, radius, density)
    L = m * spacing
    return Scene("packing", np.arange(1, n + 1, dtype=np.int64), types, x, v, radius, density,
                 params, dt, np.array([[0.0, L]] * 3), (True, True, True), np.zeros(n, bool),
                 0.2 * a0, info=dict(seed=seed, agitation=agitation, v_p=vp, lattice=m,
                                     friction=bool(friction), rolling=bool(rolling)),
                 omega=omega)


def impact_params(adhesion="reversible", damping=5e-3, unloading="linear"):
    """The paper's reference set with damping and wide non-contact adhesion (impact scene)."""
    kw = dict(damping=damping, unloading=unloading)
    if adhesion != "none":
        kw.update(adhesion=adhesion, fa=1e-4, kca=10.0)
    return Params.reference(**kw)


def impact_scene(chi=2.0, *, adhesion="reversible", damping=5e-3, unloading="linear",
                 radius2=0.8e-3, frozen=False, dt_factor=1.0, params=None):
    """Two grains (types 1 and 2) colliding head-on along x.

    Grain 1 has the paper's radius 1.1 mm, grain 2 ``radius2`` (density 2000
    kg/m^3 for both); grain 2 is held fixed if ``frozen`` (then mr = m_1).  The
    approach speed is chi v_p (eq. 13; chi = 2 goes through the kp limit
    branch and separates), and the pair starts two steps of travel outside
    the adhesion range.
    """
    p = impact_params(adhesion, damping, unloading) if params is None else params
    a1, a2 = 1.1e-3, float(radius2)
    rho = 2000.0
    m1, m2 = sphere_mass(a1, rho), sphere_mass(a2, rho)
    mr = reduced_mass(m1, math.inf if frozen else m2)
    a12 = reduced_radius(a1, a2)
    dt = dt_factor * p.recommended_dt(mr)
    vel = chi * p.v_p(mr, a12) if not p.elastic else chi * 0.1
    gap = -p.delta_a + 2.0 * vel * dt
    if frozen:
        v1, v2 = vel, 0.0
    else:
        v1, v2 = vel * m2 / (m1 + m2), -vel * m1 / (m1 + m2)
    x = np.array([[-(a1 + 0.5 * gap), 0.0, 0.0], [a2 + 0.5 * gap, 0.0, 0.0]])
    v = np.array([[v1, 0.0, 0.0], [v2, 0.0, 0.0]])
    half, side = 4.0 * (a1 + a2), 2.0 * max(a1, a2)
    box = np.array([[-half, half], [-side, side], [-side, side]])
    return Scene("impact", np.array([1, 2], np.int64), np.array([1, 2], np.int64), x, v,
                 np.array([a1, a2]), np.array([rho, rho]), {(1, 1): p, (2, 2): p, (1, 2): p},
                 dt, box, (False, False, False), np.array([False, bool(frozen)]),
                 0.1 * min(a1, a2), info=dict(chi=chi, velocity=vel, adhesion=p.adhesion,
                                              frozen=bool(frozen)))


def box_params(unloading="linear", adhesion="reversible", rolling=False):
    """The grain-wall coefficients of the box scene: sticky, plastic, damped, frictional.

    Stiffer and more adhesive than the grains' own (k1 = 120, kp = 600, kc = 100
    N/m, phi_f = 0.05, gamma_n = 4e-3 kg/s), with adhesion beyond contact of
    range fa/kca = 1.5e-5 m (fa = 1.5e-4 N, kca = 10 N/m: several steps on that
    branch when a grain leaves a wall) and friction kt = 50 N/m, mu = 0.35,
    gamma_t = 1.5e-3 kg/s; ``adhesion`` "reversible" or "jumpin".  ``rolling``:
    rolling and twisting resistance too (kr = 25 N/m, mu_r = 0.08, gamma_r =
    3e-4 kg/s, ko = 12 N/m, mu_o = 0.06, gamma_o = 1e-4 kg/s).
    """
    if adhesion not in ("reversible", "jumpin"):
        raise ValueError(f"adhesion ({adhesion!r}) must be 'reversible' or 'jumpin' for the box "
                         "scene (its walls adhere beyond contact)")
    extra = dict(kr=25.0, mu_r=0.08, gamma_r=3e-4, ko=12.0, mu_o=0.06, gamma_o=1e-4) \
        if rolling else {}
    return Params(k1=120.0, kp=600.0, kc=100.0, phi_f=0.05, damping=4e-3, unloading=unloading,
                  adhesion=adhesion, fa=1.5e-4, kca=10.0, kt=50.0, mu=0.35, gamma_t=1.5e-3,
                  **extra)


def box_scene(n=300, seed=1, *, agitation=2.0, pour=0.5, lid_speed=0.05, shear=0.5,
              gravity=9.81, dt_factor=1.0, unloading="linear", adhesion="reversible",
              rolling=False):
    """Grains poured onto a floor between side walls under a descending, shearing lid.

    The two sticky, frictional species of :func:`packing_params` fill n random
    sites of an m x m x m simple cubic lattice (spacing 2 a0, a0 = 1 mm, m =
    ceil(n^(1/3)) >= 3), periodic along y; plane walls (:func:`box_params`)
    close it: ``x`` lo and hi at 0 and m 2 a0 (side walls), ``z`` lo at 0 (the
    floor) and ``z`` hi at m 2 a0 (the lid), each touching the outer layer of
    sites.  The lid descends at ``lid_speed`` v_p and moves along y at
    ``shear`` v_p (v_p of two type-1 grains of radius a0).  The grains fall
    (mean speed ``pour`` v_p downwards, plus ``gravity`` in m/s^2 along -z),
    agitated (rms ``agitation`` v_p) and spinning (rms ``agitation`` v_p / a0
    per axis), so that wall contacts load, unload, go tensile, hold by
    adhesion beyond contact, stick and slide within a few hundred steps.  dt
    is ``dt_factor`` times the smallest ``recommended_dt`` of the type pairs and
    of the wall with the lightest grain (mr = m).  ``rolling``: grains and walls
    with rolling and twisting resistance (:func:`packing_params`,
    :func:`box_params`).
    """
    n = int(n)
    if n < 8:
        raise ValueError(f"n ({n}) must be >= 8 for the box scene")
    rng = np.random.default_rng(seed)
    params = packing_params(unloading, friction=True, rolling=rolling)
    wall_p = box_params(unloading, adhesion, rolling)
    a0, m, types, radius, x, density = _lattice_grains(n, rng)
    spacing = 2.0 * a0
    vp = params[1, 1].v_p(0.5 * sphere_mass(a0, 2000.0), a0)
    v = rng.normal(0.0, agitation * vp / math.sqrt(3.0), (n, 3))
    v[:, 2] -= pour * vp
    omega = rng.normal(0.0, agitation * vp / a0, (n, 3))
    mass_min = float(sphere_mass(radius, density).min())
    dt = dt_factor * min(_lightest_pair_dt(params, types, radius, density),
                         wall_p.recommended_dt(mass_min))
    L = m * spacing
    walls = (PlaneWall(wall_p, 0, 0.0, "lo"), PlaneWall(wall_p, 0, L, "hi"),
             PlaneWall(wall_p, 2, 0.0, "lo"),
             PlaneWall(wall_p, 2, L, "hi", velocity=-lid_speed * vp, shear=(0.0, shear * vp, 0.0)))
    g = None if gravity == 0.0 else np.array([0.0, 0.0, -float(gravity)])
    return Scene("box", np.arange(1, n + 1, dtype=np.int64), types, x, v, radius, density,
                 params, dt, np.array([[0.0, L]] * 3), (False, True, False), np.zeros(n, bool),
                 0.2 * a0, info=dict(seed=seed, agitation=agitation, pour=pour, v_p=vp, lattice=m,
                                     lid_speed=lid_speed * vp, shear=shear * vp, gravity=gravity,
                                     wall_adhesion=adhesion, rolling=bool(rolling)),
                 omega=omega, walls=walls, gravity=g)


# ------------------------------------------------------------------------------ LAMMPS
def _r(x):
    return repr(float(x))


def _write_data(scene, path):
    lines = ["LAMMPS data file: mesocontact crosscheck " + scene.name, "",
             f"{scene.n} atoms", f"{int(scene.types.max())} atom types", ""]
    for (lo, hi), ax in zip(scene.box, "xyz"):
        lines.append(f"{_r(lo)} {_r(hi)} {ax}lo {ax}hi")
    lines += ["", "Atoms # sphere", ""]
    for k in range(scene.n):
        x = scene.x[k]
        lines.append(f"{scene.ids[k]} {scene.types[k]} {_r(2.0 * scene.radius[k])} "
                     f"{_r(scene.density[k])} {_r(x[0])} {_r(x[1])} {_r(x[2])}")
    lines += ["", "Velocities", ""]
    omega = np.zeros((scene.n, 3)) if scene.omega is None else scene.omega
    # frozen grains stand still in both engines (fix freeze zeroes only f and
    # torque; the reference holds v and omega at 0)
    v_all = np.where(scene.frozen[:, None], 0.0, scene.v)
    omega = np.where(scene.frozen[:, None], 0.0, omega)
    for k in range(scene.n):
        v, w = v_all[k], omega[k]
        lines.append(f"{scene.ids[k]} {_r(v[0])} {_r(v[1])} {_r(v[2])} "
                     f"{_r(w[0])} {_r(w[1])} {_r(w[2])}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _wall_id(k):
    return f"mc_wall{k}"


def _lammps_input(scene, steps, data, atoms, local, walls_out=None):
    bnd = " ".join("p" if p else "m" for p in scene.periodic)
    cmds = [
        "units si", "atom_style sphere", "atom_modify map array", "dimension 3",
        f"boundary {bnd}", "comm_modify vel yes", f"read_data {data}",
        f"neighbor {_r(scene.skin)} bin", "neigh_modify every 1 delay 0 check yes",
        "pair_style gran/luding",
    ]
    for (ti, tj), p in sorted(scene.params.items()):
        cmds.append(f"pair_coeff {ti} {tj} {p.pair_coeff()}")
    cmds += [f"timestep {_r(scene.dt)}", "fix mc_integrate all nve/sphere"]
    # post_force fixes in the reference engine's order: walls, gravity, freeze
    for k, w in enumerate(scene.walls):
        cmds += w.lammps_commands(_wall_id(k), scene.dt, contacts=True)
    if scene.gravity is not None:
        g = float(np.linalg.norm(scene.gravity))
        cmds.append(f"fix mc_gravity all gravity {_r(g)} vector "
                    + " ".join(_r(c / g) for c in scene.gravity))
    if scene.frozen.any():
        cmds += ["group mc_frozen id " + " ".join(str(i) for i in scene.ids[scene.frozen]),
                 "fix mc_hold mc_frozen freeze"]
    # with friction also the rotation (omega, torque)
    rot = " omegax omegay omegaz tqx tqy tqz" if scene.friction else ""
    # each wall's contacts array: delta dmax k2 branch fn per grain
    rot += "".join(f" f_{_wall_id(k)}[{c}]" for k in range(len(scene.walls)) for c in range(1, 6))
    if scene.walls:
        # per wall: the force on it (f_ID[1..3] lo, [4..6] hi), its energy, its contacts
        vals = ["$(step)"]
        for k, w in enumerate(scene.walls):
            sl, wid = w.lammps_vector_slice(), _wall_id(k)
            vals += [f"$(f_{wid}[{c + 1}]:%.17g)" for c in range(sl.start, sl.stop)]
            vals += [f"$(f_{wid}:%.17g)", f"$(f_{wid}[7])"]
        cmds.append(f'fix mc_wprint all print 1 "{" ".join(vals)}" file {walls_out} screen no')
    # with rolling or twisting resistance also their torques on the first atom (p11-p14)
    pl = ["p1", "p2", "p3", "p4"] + (["p11", "p12", "p13", "p14"] if scene.resistance else [])
    cmds += [
        f"compute mc_pl all pair/local {' '.join(pl)}",
        "compute mc_pp all property/local patom1 patom2",
        f"dump mc_atoms all custom 1 {atoms} id x y z vx vy vz fx fy fz{rot}",
        "dump_modify mc_atoms format float %.17g sort id",
        f"dump mc_local all local 1 {local} c_mc_pp[1] c_mc_pp[2] "
        + " ".join(f"c_mc_pl[{k}]" for k in range(1, len(pl) + 1)),
        "dump_modify mc_local format float %.17g",
        "thermo 0",
        f"run {int(steps)}",
    ]
    return cmds


def _read_dump(path, ncols):
    """Snapshots of a LAMMPS text dump (custom or local): list of (step, rows)."""
    with open(path) as fh:
        lines = fh.read().split("\n")
    out, body, counts = [], [], []
    i, nl = 0, len(lines)
    while i < nl:
        if lines[i] != "ITEM: TIMESTEP":
            i += 1
            continue
        step = int(lines[i + 1])
        cnt = int(lines[i + 3])
        start = i + 9                       # TIMESTEP, NUMBER, BOX BOUNDS (1 + 3), header
        body.extend(lines[start:start + cnt])
        counts.append((step, cnt))
        i = start + cnt
    flat = np.fromstring(" ".join(body), sep=" ") if body else np.zeros(0)
    flat = flat.reshape(-1, ncols)
    pos = 0
    for step, cnt in counts:
        out.append((step, flat[pos:pos + cnt]))
        pos += cnt
    return out


@dataclass
class _LammpsRun:
    x: np.ndarray          # (S+1, N, 3), by atom id
    v: np.ndarray
    f: np.ndarray
    local: list            # S+1 arrays (M, 6): id1 id2 delta dmax k2 branch
    #                        (M, 10) with rolling or twisting: ... then p11 p12 p13 p14
    radius: np.ndarray     # as LAMMPS holds them (by id)
    rmass: np.ndarray
    seconds: float
    omega: np.ndarray | None = None     # (S+1, N, 3), with friction only
    torque: np.ndarray | None = None
    # with walls: (S+1, nw, N, 5) each wall fix's contacts array (delta dmax k2
    # branch fn) and (S+1, nw, 5) its force on the wall (3), energy, contacts
    wall_contacts: np.ndarray | None = None
    wall_vector: np.ndarray | None = None


def _run_lammps(scene, steps, workdir, *, timestep_warned=False, threads=1):
    """Run the scene in LAMMPS on ``threads`` OpenMP threads; its warnings reach
    Python as LammpsWarning (the time-step one left out if ``timestep_warned``:
    Python's guard has said it)."""
    from ...engines.lammps import lammps_session  # noqa: PLC0415 - lammps imported on use

    data = os.path.join(workdir, "scene.data")
    atoms = os.path.join(workdir, "atoms.dump")
    local = os.path.join(workdir, "local.dump")
    walls_out = os.path.join(workdir, "walls.txt")
    _write_data(scene, data)
    t0 = time.perf_counter()
    with lammps_session(timestep_warned=timestep_warned, threads=threads) as lmp:
        lmp.commands_list(_lammps_input(scene, steps, data, atoms, local, walls_out))
        ids = np.array(lmp.numpy.extract_atom("id"), dtype=np.int64)[:scene.n]
        order = np.argsort(ids)
        radius = np.array(lmp.numpy.extract_atom("radius"))[:scene.n][order]
        rmass = np.array(lmp.numpy.extract_atom("rmass"))[:scene.n][order]
    t_run = time.perf_counter() - t0
    nw = len(scene.walls)
    ncol = (16 if scene.friction else 10) + 5 * nw
    snaps = _read_dump(atoms, ncol)
    if len(snaps) != steps + 1:
        raise RuntimeError(f"crosscheck: LAMMPS dumped {len(snaps)} snapshots, expected {steps + 1}")
    arr = np.stack([s[1] for s in snaps])
    if not np.array_equal(arr[0, :, 0].astype(np.int64), scene.ids):
        raise RuntimeError("crosscheck: LAMMPS atom IDs differ from the scene's")
    loc = [s[1] for s in _read_dump(local, 10 if scene.resistance else 6)]
    rot = (arr[:, :, 10:13], arr[:, :, 13:16]) if scene.friction else (None, None)
    wc = wv = None
    if nw:
        c0 = ncol - 5 * nw
        wc = arr[:, :, c0:].reshape(steps + 1, scene.n, nw, 5).transpose(0, 2, 1, 3)
        wv = _read_wall_vectors(walls_out, steps, nw)
    return _LammpsRun(arr[:, :, 1:4], arr[:, :, 4:7], arr[:, :, 7:10], loc, radius, rmass, t_run,
                      *rot, wc, wv)


def _read_wall_vectors(path, steps, nw):
    """fix print's lines (step, then per wall fx fy fz energy ncontact) by step 0..steps."""
    rows = np.loadtxt(path, comments="#", ndmin=2)
    out = np.full((steps + 1, nw, 5), np.nan)
    step = rows[:, 0].astype(np.int64)
    ok = (step >= 0) & (step <= steps)
    out[step[ok]] = rows[ok, 1:].reshape(-1, nw, 5)
    if np.isnan(out[1:]).any():
        raise RuntimeError(f"crosscheck: fix print wrote no wall forces for some steps ({path})")
    return out
