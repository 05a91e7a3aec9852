"""LAMMPS (``pair_style gran/luding``) against the NumPy reference engine, step by step.

``crosscheck(scene="impact" | "packing", ...)`` runs one scene in LAMMPS and in
:class:`mesocontact.engines.reference.ReferenceEngine` from bit-identical initial states
and compares them in two ways:

(a) **synchronised**: LAMMPS runs once (a single ``run S``, so nothing perturbs
    it) and dumps its state at every step at full precision (``%.17g``
    round-trips a double exactly): per atom ``x v f``, per pair (``compute
    pair/local p1 p2 p3 p4`` with ``property/local patom1 patom2``) the overlap,
    the history ``dmax``, ``k2`` and the branch.  For each step n -> n+1 the
    reference rebuilds the state LAMMPS's force evaluation saw, exactly as
    ``fix nve/sphere`` formed it (model.md sec. 8):

    * ``v_{n+1/2} = v_n + dtfm f_n`` with LAMMPS's own ``dtfm = (dt/2) / rmass``
      (same operations in the same order, so bit-identical);
    * ``x_{n+1}``: the dumped positions of step n+1 (the force evaluation of step
      n+1 happened at them; the reconstruction ``x_n + dt v_{n+1/2}`` is checked
      to agree to the last bit, modulo the periodic wrap);
    * history: LAMMPS's ``dmax`` after step n (what pair/local reports at the end
      of step n is the stored history; before step 1 it is empty), and for
      jump-in adhesion the ``touched`` flag, which is a function of the overlap
      sequence alone and is propagated by the reference from LAMMPS's overlaps;

    * with friction (``friction=True``, packing only): ``omega_{n+1/2} = omega_n
      + dtirotate T_n``, as ``fix nve/sphere`` forms it, and the tangential
      springs ``xi`` as the reference's own previous synchronised evaluation
      left them (LAMMPS's pair/local reports them re-evaluated at the end of
      the step, not as stored);

    then calls :meth:`ReferenceEngine.evaluate` and compares its forces (and
    with friction its torques) with LAMMPS's ``f_{n+1}`` (``T_{n+1}``) and its
    new history with LAMMPS's ``dmax_{n+1}``.
    Nothing accumulates, so the difference is the round-off of one evaluation
    (different but equivalent formulas, summation order, periodic images).

(b) **free-running**: the reference integrates on its own from the same initial
    state and its trajectory is compared with LAMMPS's at every step.  Two
    grains agree to round-off over the whole collision; in a packing the
    round-off difference grows chaotically (measured: 1e-15 a after 50 steps,
    1e-13 a after 500, 2e-9 a after 4000 for 300 grains, i.e. an e-folding
    time of ~350 steps, a few contact times), so it is bounded only over the
    first 10 steps, by what mode (a)'s tolerance implies (:func:`_free_bound`,
    ~1e-12 a; measured: bit-identical positions).

Scenes (SI units):

* ``packing``: N sticky (reversible adhesion, ``kc > 0``), plastic, damped
  grains of two types with different coefficients (so the I-J mixing rule is
  exercised) and polydisperse radii on a jittered simple cubic lattice in a
  periodic box, touching and agitated (random velocities, rms twice the plastic
  limit velocity ``v_p``), so that within a hundred steps contacts visit every
  branch: loading, un/reloading on k2, tensile, non-contact adhesion, and the
  kp limit branch beyond delta_p.  Branch visits (pair-steps) are counted from
  LAMMPS's pair/local and from the synchronised reference; a branch never
  visited is a failure.  ``friction=True`` adds tangential springs to both
  species and spins the grains: contacts then stick and slide (counted).
* ``impact``: two grains (types 1 and 2, unequal radii by default; optionally a
  frozen partner) collide head-on with adhesion and damping at chi = 2, through
  every branch.

The pass criterion of mode (a) is ``max relative force difference <= tol``
(default 1e-10): per step, the largest difference of a per-atom force vector
over the largest pair force of that step; with friction also the largest
torque difference over the largest tangential force times the largest radius
(measured 6e-14 for 300 grains and 500 steps).  Round-off gives 1e-16 to 1e-13:
the largest term is the periodic image (LAMMPS subtracts the ghost position
``x_j + L``, the reference ``(x_i - x_j) - L``), an overlap difference of
``eps L`` (2e-18 m) and a force difference ``kp eps L``, relative ``eps L /
delta`` ~ 1e-14 to 1e-13 (it grows as a packing cools and forces drop); then
the un/reloading force ``k2 delta - (kp - k1) s d`` (C++) vs ``k2 (delta -
delta0)`` (Python), which cancel near f = 0.  The law's two discontinuities
(the viscous term ``gamma_n vn`` switching on at delta = 0, the jump to
``-fa`` at first contact with jump-in) could exceed the tolerance only if
round-off moved an overlap across zero, i.e. if |delta| < ~1e-17 m at a step:
pairs with |delta| < 1e-12 a are counted (``near_discontinuity``; none seen).

Branch codes: pair/local (``single()``) re-evaluates each pair at the end of
the step from the history already lowered by the tensile rule, whose k2 line
passes through (delta, -kc delta) only to round-off, so a tensile step is
reported as 3 or 2 at random (57% as 2 in the 300-grain packing); the
reference's code is that of the step itself.  The differences are tabulated;
only "ref 3 / LAMMPS 2" is expected.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

from ..params import Params, reduced_mass, reduced_radius, sphere_mass

__all__ = ["Scene", "CrosscheckReport", "packing_scene", "impact_scene", "crosscheck",
           "register"]

SCENES = ("impact", "packing")
BRANCH_NAMES = {1: "loading", 2: "k2", 3: "tensile", 4: "non-contact", 5: "dmax>delta_p"}
LIMIT = 5                      # pseudo branch code: dmax beyond delta_p (kp limit branch)
DEFAULT_TOL = 1e-10            # mode (a) pass criterion, relative force difference
FREE_STEPS = 10                # mode (b) is bounded over this many first steps


# ----------------------------------------------------------------------------- scenes
@dataclass
class Scene:
    """Initial state and parameters shared by both engines (SI units).

    ``params`` maps type pairs to :class:`Params` (unset I != J pairs are mixed
    by both engines); ``box`` is ``(lo, hi)`` per axis and ``periodic`` says which
    axes wrap (non-periodic axes are shrink-wrapped in LAMMPS, open in the
    reference).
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

    @property
    def n(self):
        return len(self.ids)

    @property
    def friction(self):
        """True when some type pair has tangential friction (then rotation is compared)."""
        return any(p.tangential is not None for p in self.params.values())

    def pair_params(self, ti, tj):
        """Parameters of type pair (ti, tj), mixed if not set (interfaces.md rule)."""
        key = (min(ti, tj), max(ti, tj))
        if key in self.params:
            return self.params[key]
        return self.params[ti, ti].mixed(self.params[tj, tj])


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


def packing_params(unloading="linear", friction=False):
    """The two grain species of the packing scene (reversible adhesion, damping, kc > 0).

    Type 1 is the paper's reference set (k1 = 100, kp = 500, kc = 100 N/m,
    phi_f = 0.05) with gamma_n = 5e-3 kg/s; type 2 is stiffer and less plastic.
    The non-contact adhesion is made much wider than the paper's (fa = 1e-4 N,
    kca = 10 N/m: |delta_a| = 1e-5 m, 15% of delta_p) so that separating pairs
    spend several steps on that branch.  ``friction``: tangential springs too
    (type 1: kt = 40 N/m, mu = 0.4, gamma_t = 2e-3 kg/s; type 2: 60, 0.25,
    1e-3; the 1-2 pair mixed), soft enough that contacts both stick and slide.
    """
    t1 = dict(kt=40.0, mu=0.4, gamma_t=2e-3) if friction else {}
    t2 = dict(kt=60.0, mu=0.25, gamma_t=1e-3) if friction else {}
    p1 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3, unloading=unloading,
                adhesion="reversible", fa=1e-4, kca=10.0, **t1)
    p2 = Params(k1=150.0, kp=600.0, kc=80.0, phi_f=0.04, damping=4e-3, unloading=unloading,
                adhesion="reversible", fa=2e-4, kca=12.0, **t2)
    return {(1, 1): p1, (2, 2): p2}


def packing_scene(n=300, seed=1, *, agitation=2.0, dt_factor=1.0, unloading="linear",
                  friction=False):
    """A touching, agitated, periodic packing of two species (see module docstring).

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
    """
    n = int(n)
    if n < 8:
        raise ValueError(f"n ({n}) must be >= 8 for the packing scene")
    rng = np.random.default_rng(seed)
    params = packing_params(unloading, friction)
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
    density = np.full(n, 2000.0)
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
                                     friction=bool(friction)), omega=omega)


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


def _lammps_input(scene, steps, data, atoms, local):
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
    if scene.frozen.any():
        cmds += ["group mc_frozen id " + " ".join(str(i) for i in scene.ids[scene.frozen]),
                 "fix mc_hold mc_frozen freeze"]
    # with friction also the rotation (omega, torque)
    rot = " omegax omegay omegaz tqx tqy tqz" if scene.friction else ""
    cmds += [
        "compute mc_pl all pair/local p1 p2 p3 p4",
        "compute mc_pp all property/local patom1 patom2",
        f"dump mc_atoms all custom 1 {atoms} id x y z vx vy vz fx fy fz{rot}",
        "dump_modify mc_atoms format float %.17g sort id",
        f"dump mc_local all local 1 {local} c_mc_pp[1] c_mc_pp[2] "
        "c_mc_pl[1] c_mc_pl[2] c_mc_pl[3] c_mc_pl[4]",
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
    radius: np.ndarray     # as LAMMPS holds them (by id)
    rmass: np.ndarray
    seconds: float
    omega: np.ndarray | None = None     # (S+1, N, 3), with friction only
    torque: np.ndarray | None = None


def _run_lammps(scene, steps, workdir):
    from ..engines.lammps import open_lammps  # noqa: PLC0415 - lammps imported on use

    data = os.path.join(workdir, "scene.data")
    atoms = os.path.join(workdir, "atoms.dump")
    local = os.path.join(workdir, "local.dump")
    _write_data(scene, data)
    t0 = time.perf_counter()
    lmp = open_lammps()
    try:
        lmp.commands_list(_lammps_input(scene, steps, data, atoms, local))
        ids = np.array(lmp.numpy.extract_atom("id"), dtype=np.int64)[:scene.n]
        order = np.argsort(ids)
        radius = np.array(lmp.numpy.extract_atom("radius"))[:scene.n][order]
        rmass = np.array(lmp.numpy.extract_atom("rmass"))[:scene.n][order]
    finally:
        lmp.close()
    t_run = time.perf_counter() - t0
    snaps = _read_dump(atoms, 16 if scene.friction else 10)
    if len(snaps) != steps + 1:
        raise RuntimeError(f"crosscheck: LAMMPS dumped {len(snaps)} snapshots, expected {steps + 1}")
    arr = np.stack([s[1] for s in snaps])
    if not np.array_equal(arr[0, :, 0].astype(np.int64), scene.ids):
        raise RuntimeError("crosscheck: LAMMPS atom IDs differ from the scene's")
    loc = [s[1] for s in _read_dump(local, 6)]
    rot = (arr[:, :, 10:13], arr[:, :, 13:16]) if scene.friction else (None, None)
    return _LammpsRun(arr[:, :, 1:4], arr[:, :, 4:7], arr[:, :, 7:10], loc, radius, rmass, t_run,
                      *rot)


# ------------------------------------------------------------------------- reference
def _reference(scene, run):
    from ..engines.reference import ReferenceEngine  # noqa: PLC0415

    periodic = [tuple(b) if p else None for b, p in zip(scene.box, scene.periodic)]
    return ReferenceEngine(run.x[0], run.v[0], run.radius, run.rmass, scene.params, scene.dt,
                           ids=scene.ids, types=scene.types,
                           box=periodic if any(scene.periodic) else None,
                           frozen=scene.frozen, skin=scene.skin,
                           omega=run.omega[0] if scene.friction else None)


def _min_image(d, scene):
    d = d.copy()
    for k, p in enumerate(scene.periodic):
        if p:
            L = scene.box[k, 1] - scene.box[k, 0]
            d[..., k] -= L * np.rint(d[..., k] / L)
    return d


def _pair_tables(scene):
    """delta_p / a12 per type pair (for the kp-limit count), indexed [ti, tj]."""
    tmax = int(scene.types.max())
    dp_per_a12 = np.full((tmax + 1, tmax + 1), np.inf)
    for a in np.unique(scene.types).tolist():
        for b in np.unique(scene.types).tolist():
            dp_per_a12[a, b] = scene.pair_params(a, b).delta_p(1.0)
    return dp_per_a12


@dataclass
class _Sync:
    rel_force: np.ndarray       # per step n = 1..S
    abs_force: np.ndarray
    fscale: np.ndarray
    dmax_abs: np.ndarray        # max |dmax_lmp - dmax_ref| per step
    dmax_rel: np.ndarray        # ... / delta_p of the pair
    delta_abs: np.ndarray       # max |delta_lmp - delta_ref|
    k2_rel: np.ndarray          # max |k2_lmp - k2_ref| / k2_ref (contacts)
    recon: np.ndarray           # max |x_{n+1} - (x_n + dt v_{n+1/2})| (min image)
    contacts: np.ndarray        # pairs in contact per step (LAMMPS)
    pair_mismatch: int          # pairs in range in one engine only
    branch_lmp: dict
    branch_ref: dict
    branch_pairs: dict          # distinct pairs that visited each branch (LAMMPS)
    branch_mismatch: dict       # (ref, lmp) -> count
    near_discontinuity: int
    seconds: float
    # with friction (None without): per step, the torque difference over the
    # largest tangential force times the largest radius; pair-steps in contact
    # sticking / sliding
    rel_torque: np.ndarray | None = None
    stick: int = 0
    slip: int = 0


def _synchronised(scene, run, steps):
    t0 = time.perf_counter()
    ref = _reference(scene, run)
    ids = scene.ids
    base = int(ids.max()) + 1
    tidx = np.zeros(base, np.int64)
    tidx[ids] = scene.types
    rad = np.zeros(base)
    rad[ids] = run.radius
    dp_per_a12 = _pair_tables(scene)
    nt = int(scene.types.max()) + 1
    reach = np.zeros((nt, nt))              # |delta_a| of each type pair (0 without adhesion)
    for ti in range(1, nt):
        for tj in range(1, nt):
            reach[ti, tj] = -scene.pair_params(ti, tj).delta_a
    jumpin = any(p.adhesion == "jumpin" for p in scene.params.values())
    dtf = 0.5 * scene.dt                    # fix nve/sphere: dtf = 0.5 dt ftm2v (si: 1)
    dtfm = dtf / run.rmass                  # ... dtfm = dtf / rmass[i]
    fric = scene.friction
    # ... dtirotate = (dtf / INERTIA) / (radius^2 rmass), INERTIA = 0.4
    dtirot = (dtf / 0.4) / (run.radius * run.radius * run.rmass)
    S = steps
    out = {k: np.zeros(S) for k in ("rel", "abs", "fs", "dma", "dmr", "dla", "k2r", "rec",
                                    "trel")}
    stick = slip = 0
    contacts = np.zeros(S, np.int64)
    blmp = dict.fromkeys(range(1, 6), 0)
    bref = dict.fromkeys(range(1, 6), 0)
    bpairs = {k: set() for k in range(1, 6)}
    bmis = {}
    mismatch = 0
    near = 0
    hist = {}                               # LAMMPS's stored history before step 1: empty
    touched = {}                            # jump-in flags, propagated from LAMMPS overlaps
    # friction: the springs are carried by the reference from its own previous
    # evaluation (pair/local's p8-p10 are re-evaluated at the end of the step,
    # with the full-step velocity in the damped Coulomb limit: not the stored xi)
    xi = {}
    for n in range(S):
        vh = run.v[n] + dtfm[:, None] * run.f[n]
        vh[scene.frozen] = 0.0
        x1 = run.x[n + 1]
        out["rec"][n] = np.max(np.abs(_min_image(x1 - (run.x[n] + scene.dt * vh), scene)))
        if fric:
            wh = run.omega[n] + dtirot[:, None] * run.torque[n]
            wh[scene.frozen] = 0.0
            ev = ref.evaluate(x1, vh, hist, update=True, omega=wh, xi=xi)
            dT = np.sqrt(np.max(np.sum((ev.torques - run.torque[n + 1]) ** 2, axis=1)))
            ts = float(np.max(np.linalg.norm(ev.ft, axis=1), initial=0.0)) * float(run.radius.max())
            out["trel"][n] = _relative(dT, ts)
            contact = ev.delta > 0.0
            slip += int(np.count_nonzero(ev.slip & contact))
            stick += int(np.count_nonzero(~ev.slip & contact))
        else:
            ev = ref.evaluate(x1, vh, hist, update=True)
        dF = np.sqrt(np.max(np.sum((ev.forces - run.f[n + 1]) ** 2, axis=1)))
        fs = float(np.max(np.abs(ev.f), initial=0.0))
        out["abs"][n], out["fs"][n] = dF, fs
        out["rel"][n] = _relative(dF, fs)
        near += int(np.count_nonzero(np.abs(ev.delta) < 1e-12 * rad[ev.pairs[:, 0]]))

        # LAMMPS pairs after step n+1 (pair/local also lists pairs out of reach)
        loc = run.local[n + 1]
        i1 = loc[:, 0].astype(np.int64)
        i2 = loc[:, 1].astype(np.int64)
        br = loc[:, 5].astype(np.int64)
        keep = loc[:, 2] > -reach[tidx[i1], tidx[i2]]
        lo, hi = np.minimum(i1, i2)[keep], np.maximum(i1, i2)[keep]
        ld, lm, lk, lb = loc[keep, 2], loc[keep, 3], loc[keep, 4], br[keep]
        lkey = lo * base + hi
        o = np.argsort(lkey)
        lkey, lo, hi, ld, lm, lk, lb = (a[o] for a in (lkey, lo, hi, ld, lm, lk, lb))
        rkey = ev.pairs[:, 0] * base + ev.pairs[:, 1]
        common, il, ir = np.intersect1d(lkey, rkey, assume_unique=True, return_indices=True)
        only_l = np.setdiff1d(lkey, common)
        only_r = np.setdiff1d(rkey, common)
        mismatch += len(only_l) + len(only_r)
        dpair = dp_per_a12[tidx[lo], tidx[hi]] * 2.0 * rad[lo] * rad[hi] / (rad[lo] + rad[hi])
        ddm = np.abs(lm[il] - ev.dmax[ir])
        extra = [np.abs(lm[np.isin(lkey, only_l)]), np.abs(ev.dmax[np.isin(rkey, only_r)])]
        dm_abs = max([float(np.max(a, initial=0.0)) for a in [ddm] + extra])
        out["dma"][n] = dm_abs
        out["dmr"][n] = float(np.max(ddm / dpair[il], initial=0.0))
        out["dla"][n] = float(np.max(np.abs(ld[il] - ev.delta[ir]), initial=0.0))
        c = ev.delta[ir] > 0.0
        out["k2r"][n] = float(np.max(np.abs(lk[il][c] - ev.k2[ir][c]) / ev.k2[ir][c], initial=0.0))
        contacts[n] = int(np.count_nonzero(ld > 0.0))
        for b in range(1, 5):
            sel = lb == b
            blmp[b] += int(np.count_nonzero(sel))
            bref[b] += int(np.count_nonzero(ev.branch == b))
            bpairs[b].update(lkey[sel].tolist())
        lim = lm > dpair
        blmp[LIMIT] += int(np.count_nonzero(lim))
        bpairs[LIMIT].update(lkey[lim].tolist())
        rdp = dp_per_a12[tidx[ev.pairs[:, 0]], tidx[ev.pairs[:, 1]]] * \
            2.0 * rad[ev.pairs[:, 0]] * rad[ev.pairs[:, 1]] / (rad[ev.pairs[:, 0]] + rad[ev.pairs[:, 1]])
        bref[LIMIT] += int(np.count_nonzero(ev.dmax > rdp))
        bl, brr = lb[il], ev.branch[ir].astype(np.int64)
        for a, b in zip(brr[bl != brr].tolist(), bl[bl != brr].tolist()):
            bmis[a, b] = bmis.get((a, b), 0) + 1

        # the history LAMMPS holds after step n+1, for the next evaluation
        if jumpin:
            touched = {k: v[1] for k, v in ev.history_new.items() if v[1]}
        nz = lm != 0.0
        hist = {(int(a), int(b)): (float(d), touched.get((int(a), int(b)), 0))
                for a, b, d in zip(lo[nz], hi[nz], lm[nz])}
        for k, t in touched.items():
            if k not in hist:
                hist[k] = (0.0, t)
        if fric:
            xi = ev.xi_new
    return _Sync(out["rel"], out["abs"], out["fs"], out["dma"], out["dmr"], out["dla"], out["k2r"],
                 out["rec"], contacts, mismatch, blmp, bref, {k: len(v) for k, v in bpairs.items()},
                 bmis, near, time.perf_counter() - t0,
                 out["trel"] if fric else None, stick, slip)


def _relative(diff, scale):
    """diff / scale, 0 when both vanish, inf for a difference where nothing acts."""
    if scale > 0.0:
        return diff / scale
    return 0.0 if diff == 0.0 else math.inf


@dataclass
class _Free:
    dx: np.ndarray       # per step 1..S: max |x_ref - x_lmp| (min image), distance
    dv: np.ndarray       # per step: max |v_ref - v_lmp|, distance/time
    seconds: float


def _free_running(scene, run, steps):
    t0 = time.perf_counter()
    eng = _reference(scene, run)
    eng.setup()
    dx, dv = np.zeros(steps), np.zeros(steps)
    for n in range(steps):
        eng.step()
        dx[n] = np.max(np.abs(_min_image(eng.x - run.x[n + 1], scene)))
        dv[n] = np.max(np.abs(eng.v - run.v[n + 1]))
    return _Free(dx, dv, time.perf_counter() - t0)


def _free_bound(scene, run, sync, nsteps, tol):
    """Largest |x_ref - x_lmp| allowed after ``nsteps`` free steps, distance.

    If every force evaluation agrees to ``tol`` (mode a) the two trajectories
    differ by a forcing of at most ``e = tol Fmax + 4 eps |F|max`` per step (the
    second term: the kick ``dt/2 F/m`` rounded differently); a deviation driven by
    it through stiffnesses up to ``z kp`` (z = 12 contacts, the kissing number)
    obeys ``dx'' <= w^2 dx + e/m``, so ``dx(t) <= e t^2/(2 m) cosh(w t)`` with
    ``w = sqrt(12 kp / m)``; the drift ``x += dt v`` adds ``2 eps |x|`` per step.
    Over a fraction of a contact time (w t ~ 1) this is a round-off-sized bound;
    beyond it chaos takes over and no bound is claimed.
    """
    eps = np.finfo(float).eps
    k = max(1, min(nsteps, len(sync.fscale)))
    mob = ~scene.frozen
    m = float(run.rmass[mob].min())
    kp = max(p.kp for p in (scene.pair_params(a, b) for a in np.unique(scene.types).tolist()
                            for b in np.unique(scene.types).tolist()))
    fmax = float(np.max(sync.fscale[:k], initial=0.0))
    fatom = float(np.max(np.abs(run.f[:k + 1]), initial=0.0))
    e = tol * fmax + 4.0 * eps * fatom
    t = k * scene.dt
    w = math.sqrt(12.0 * kp / m)
    xmax = float(np.max(np.abs(run.x[:k + 1]))) + float(np.max(scene.box[:, 1] - scene.box[:, 0]))
    return e * 0.5 * t * t * (1.0 + 1.0 / k) / m * math.cosh(w * t) + 2.0 * k * eps * xmax


# ---------------------------------------------------------------------------- report
@dataclass
class CrosscheckReport:
    """Outcome of :func:`crosscheck`; all per-step arrays are indexed by step - 1.

    Mode (a): ``max_rel_force`` (the pass criterion), ``max_dmax_diff`` (m),
    ``max_dmax_rel`` (over delta_p of the pair), ``max_delta_diff``,
    ``max_k2_rel``, ``branch_lammps`` / ``branch_reference`` (pair-steps per
    branch name), ``branch_pairs`` (distinct pairs per branch); with friction
    ``max_rel_torque`` (a pass criterion: torque difference over the largest
    tangential force times the largest radius) and the contact pair-steps that
    ``stick`` and ``slip`` (None, 0, 0 without friction). Mode (b):
    ``free_dx`` / ``free_dv`` per step and ``free_dx_rel`` (over the smallest
    radius) / ``free_dv_rel`` (over the initial largest speed).
    ``failures`` lists what failed; ``passed`` is ``not failures``.
    """

    scene: str
    n: int
    steps: int
    dt: float
    seed: int | None
    tol: float
    tol_free: float
    max_rel_force: float
    max_dmax_diff: float
    max_dmax_rel: float
    max_delta_diff: float
    max_k2_rel: float
    max_reconstruction: float
    pair_mismatch: int
    near_discontinuity: int
    branch_lammps: dict
    branch_reference: dict
    branch_pairs: dict
    branch_mismatch: dict
    rel_force: np.ndarray = field(repr=False)
    dmax_diff: np.ndarray = field(repr=False)
    contacts: np.ndarray = field(repr=False)
    free_dx: np.ndarray = field(repr=False)
    free_dv: np.ndarray = field(repr=False)
    max_rel_torque: float | None = None
    stick: int = 0
    slip: int = 0
    rel_torque: np.ndarray | None = field(default=None, repr=False)
    length_scale: float = 1.0
    speed_scale: float = 1.0
    seconds: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)

    @property
    def passed(self):
        return not self.failures

    @property
    def free_dx_rel(self):
        return self.free_dx / self.length_scale

    @property
    def free_dv_rel(self):
        return self.free_dv / self.speed_scale

    def free_horizon(self, level):
        """First step at which max |dx| / a_min exceeds ``level`` (None if never)."""
        k = np.flatnonzero(self.free_dx_rel > level)
        return int(k[0]) + 1 if k.size else None

    def to_dict(self):
        """The numbers, JSON-ready (per-step arrays summarised at a few steps)."""
        marks = _marks(self.steps)
        return dict(
            scene=self.scene, n=self.n, steps=self.steps, dt=self.dt, seed=self.seed,
            tol=self.tol, tol_free=self.tol_free, passed=self.passed, failures=self.failures,
            max_rel_force=self.max_rel_force, max_dmax_diff=self.max_dmax_diff,
            max_dmax_rel=self.max_dmax_rel, max_delta_diff=self.max_delta_diff,
            max_k2_rel=self.max_k2_rel, max_reconstruction=self.max_reconstruction,
            pair_mismatch=self.pair_mismatch, near_discontinuity=self.near_discontinuity,
            branch_lammps=self.branch_lammps, branch_reference=self.branch_reference,
            branch_pairs=self.branch_pairs,
            branch_mismatch={f"ref{a}->lammps{b}": c for (a, b), c in self.branch_mismatch.items()},
            max_rel_torque=self.max_rel_torque,
            stick=self.stick, slip=self.slip,
            free_dx_rel={str(s): float(self.free_dx_rel[s - 1]) for s in marks},
            free_dv_rel={str(s): float(self.free_dv_rel[s - 1]) for s in marks},
            free_max_dx_rel_first=float(np.max(self.free_dx_rel[:FREE_STEPS], initial=0.0)),
            free_max_dx_rel=float(np.max(self.free_dx_rel, initial=0.0)),
            free_horizon_1e_6=self.free_horizon(1e-6),
            seconds=self.seconds, info=self.info)


def _marks(steps):
    m = [s for s in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000) if s < steps]
    return m + [steps] if steps >= 1 else []


def crosscheck(scene="packing", n=None, steps=None, seed=1, *, tol=DEFAULT_TOL,
               tol_free=None, require_branches=None, keep=None, **scene_kw):
    """Run a scene in LAMMPS and in the reference engine; compare both modes.

    Parameters
    ----------
    scene : {"packing", "impact"} or Scene
    n : int, optional
        Number of grains of the packing (default 300; ignored for impact).
    steps : int, optional
        Steps of the single LAMMPS run (default 500 packing, 300 impact).
    seed : int
        Packing seed.
    tol : float
        Mode (a) tolerance on the max relative force difference.
    tol_free : float, optional
        Mode (b) bound on max |dx| / a_min over the first 10 steps; default: the
        bound implied by ``tol`` (see :func:`_free_bound`; ~1e-12 for the scenes).
    require_branches : bool, optional
        Fail if a branch (1-4 or dmax > delta_p) was never visited in LAMMPS;
        default True for the packing, False for the impact.
    keep : str, optional
        Directory in which to keep the LAMMPS data file and dumps.
    **scene_kw
        Passed to :func:`packing_scene` or :func:`impact_scene`.

    Returns
    -------
    CrosscheckReport
    """
    t_all = time.perf_counter()
    if isinstance(scene, Scene):
        sc = scene
    elif scene == "packing":
        sc = packing_scene(300 if n is None else n, seed, **scene_kw)
    elif scene == "impact":
        if scene_kw.pop("friction", False):
            raise ValueError("friction applies to the packing scene (the impact is head-on: "
                             "no tangential motion)")
        sc = impact_scene(**scene_kw)
    else:
        raise ValueError(f"scene must be one of {SCENES} or a Scene, got {scene!r}")
    steps = (500 if sc.name == "packing" else 300) if steps is None else int(steps)
    if steps < 1:
        raise ValueError(f"steps ({steps}) must be >= 1")
    if require_branches is None:
        require_branches = sc.name == "packing"

    if keep:
        os.makedirs(keep, exist_ok=True)
        run = _run_lammps(sc, steps, keep)
    else:
        with tempfile.TemporaryDirectory(prefix="mesocontact-crosscheck-") as tmp:
            run = _run_lammps(sc, steps, tmp)
    sync = _synchronised(sc, run, steps)
    free = _free_running(sc, run, steps)
    if tol_free is None:
        tol_free = _free_bound(sc, run, sync, FREE_STEPS, tol) / float(run.radius.min())

    names = BRANCH_NAMES
    speed = float(np.max(np.linalg.norm(run.v[0], axis=1)))
    rep = CrosscheckReport(
        scene=sc.name, n=sc.n, steps=steps, dt=sc.dt, seed=seed if sc.name == "packing" else None,
        tol=tol, tol_free=tol_free, max_rel_force=float(np.max(sync.rel_force)),
        max_dmax_diff=float(np.max(sync.dmax_abs)), max_dmax_rel=float(np.max(sync.dmax_rel)),
        max_delta_diff=float(np.max(sync.delta_abs)), max_k2_rel=float(np.max(sync.k2_rel)),
        max_reconstruction=float(np.max(sync.recon)), pair_mismatch=sync.pair_mismatch,
        near_discontinuity=sync.near_discontinuity,
        branch_lammps={names[k]: v for k, v in sync.branch_lmp.items()},
        branch_reference={names[k]: v for k, v in sync.branch_ref.items()},
        branch_pairs={names[k]: v for k, v in sync.branch_pairs.items()},
        branch_mismatch=sync.branch_mismatch, rel_force=sync.rel_force,
        dmax_diff=sync.dmax_abs, contacts=sync.contacts, free_dx=free.dx, free_dv=free.dv,
        max_rel_torque=None if sync.rel_torque is None else float(np.max(sync.rel_torque)),
        stick=sync.stick, slip=sync.slip, rel_torque=sync.rel_torque,
        length_scale=float(run.radius.min()), speed_scale=speed if speed > 0 else 1.0,
        seconds=dict(lammps=run.seconds, synchronised=sync.seconds, free=free.seconds),
        info=dict(sc.info))
    if not rep.max_rel_force <= tol:
        rep.failures.append(f"mode (a): max relative force difference {rep.max_rel_force:.3g} "
                            f"> tol {tol:g}")
    if rep.max_rel_torque is not None and not rep.max_rel_torque <= tol:
        rep.failures.append(f"mode (a): max relative torque difference {rep.max_rel_torque:.3g} "
                            f"> tol {tol:g}")
    if sync.pair_mismatch:
        rep.failures.append(f"mode (a): {sync.pair_mismatch} pair-steps in range in one engine only")
    first = float(np.max(rep.free_dx_rel[:FREE_STEPS], initial=0.0))
    if not first <= tol_free:
        rep.failures.append(f"mode (b): max |dx|/a_min over the first {FREE_STEPS} steps "
                            f"{first:.3g} > {tol_free:g}")
    if require_branches:
        for who, counts in (("LAMMPS", sync.branch_lmp), ("the reference", sync.branch_ref)):
            missing = [names[k] for k, c in counts.items() if c == 0]
            if missing:
                rep.failures.append(f"branches never visited ({who}): " + ", ".join(missing))
    rep.seconds["total"] = time.perf_counter() - t_all
    return rep


# ------------------------------------------------------------------------------- CLI
def format_report(rep: CrosscheckReport) -> str:
    """The short human-readable table printed by the CLI."""
    s = rep.seconds
    lines = [
        f"crosscheck {rep.scene}: {rep.n} grains, {rep.steps} steps of dt = {rep.dt:.4g} s"
        + (f", seed {rep.seed}" if rep.seed is not None else "")
        + f"  (LAMMPS {s.get('lammps', 0):.1f} s, synchronised {s.get('synchronised', 0):.1f} s, "
          f"free {s.get('free', 0):.1f} s)",
        "",
        "(a) synchronised: the reference evaluates LAMMPS's state (x, v_1/2, history) each step",
        f"{'step':>7} {'contacts':>9} {'max|dF|/Fmax':>14} {'max|d dmax| m':>14}",
    ]
    marks = _marks(rep.steps)
    worst = int(np.argmax(rep.rel_force)) + 1
    for st in sorted(set(marks + [worst])):
        lines.append(f"{st:>7} {rep.contacts[st - 1]:>9} {rep.rel_force[st - 1]:>14.3e} "
                     f"{rep.dmax_diff[st - 1]:>14.3e}" + ("   <- worst" if st == worst else ""))
    lines += [
        f"  max |d dmax| = {rep.max_dmax_diff:.3e} m ({rep.max_dmax_rel:.3e} delta_p), "
        f"max |d delta| = {rep.max_delta_diff:.3e} m, max |d k2|/k2 = {rep.max_k2_rel:.3e}",
        f"  x_(n+1) = x_n + dt v_(n+1/2) reproduced to {rep.max_reconstruction:.3e} m; "
        f"pairs in range in one engine only: {rep.pair_mismatch}; "
        f"pairs within 1e-12 a of delta = 0: {rep.near_discontinuity}",
    ]
    if rep.max_rel_torque is not None:
        lines.append(f"  friction: max |dT|/(ft_max a_max) = {rep.max_rel_torque:.3e}; "
                     f"contact pair-steps sticking {rep.stick}, sliding {rep.slip}")
    lines += [
        "",
        f"{'branch visits (pair-steps)':<28} {'LAMMPS':>9} {'reference':>10} {'pairs':>7}",
    ]
    for name in BRANCH_NAMES.values():
        lines.append(f"  {name:<26} {rep.branch_lammps[name]:>9} {rep.branch_reference[name]:>10} "
                     f"{rep.branch_pairs[name]:>7}")
    if rep.branch_mismatch:
        mm = ", ".join(f"ref {a} / LAMMPS {b}: {c}" for (a, b), c in sorted(rep.branch_mismatch.items()))
        lines.append(f"  branch code differences (pair/local re-evaluates at the end of the step): {mm}")
    lines += [
        "",
        "(b) free-running: both integrate alone; max |dx|/a_min and max |dv|/v_max(0)",
        f"{'step':>7} {'|dx|/a':>12} {'|dv|/v':>12}",
    ]
    for st in marks:
        lines.append(f"{st:>7} {rep.free_dx_rel[st - 1]:>12.3e} {rep.free_dv_rel[st - 1]:>12.3e}")
    hz = rep.free_horizon(1e-6)
    lines.append(f"  first {FREE_STEPS} steps: max |dx|/a = "
                 f"{np.max(rep.free_dx_rel[:FREE_STEPS], initial=0.0):.3e} (bound {rep.tol_free:g}); "
                 + (f"|dx|/a > 1e-6 from step {hz}" if hz else "|dx|/a <= 1e-6 throughout"))
    lines.append("")
    for f in rep.failures:
        lines.append("FAIL: " + f)
    lines.append("PASS" if rep.passed else "FAILED")
    lines.append(f"max relative force difference: {rep.max_rel_force:.3e}")
    return "\n".join(lines)


def _main(args) -> int:
    kw = dict(friction=True) if args.friction else {}
    if args.scene == "packing":
        kw.update(agitation=args.agitation, unloading=args.unloading)
    else:
        kw.update(chi=args.chi, adhesion=args.adhesion, frozen=args.frozen,
                  unloading=args.unloading)
        if args.radius2 is not None:
            kw["radius2"] = args.radius2
    kw["dt_factor"] = args.dt_factor
    rep = crosscheck(args.scene, n=args.n, steps=args.steps, seed=args.seed, tol=args.tol,
                     tol_free=args.tol_free, keep=args.keep, **kw)
    print(format_report(rep))
    if args.json:
        from ..cli.common import emit_json  # noqa: PLC0415

        emit_json(rep.to_dict())
    return 0 if rep.passed else 1


def register(subparsers) -> None:
    """Add the ``crosscheck`` subcommand to the ``mesocontact`` CLI."""
    p = subparsers.add_parser(
        "crosscheck", help="LAMMPS against the reference engine, synchronised and free-running",
        description=__doc__.split("\n\n")[0] + " Prints a table; the last line is "
        "'max relative force difference: X' (or one JSON object with --json). Exits non-zero "
        "when a check fails.")
    p.add_argument("--scene", choices=SCENES, default="packing", help="default packing")
    p.add_argument("--n", type=int, default=None, help="grains in the packing (default 300)")
    p.add_argument("--steps", type=int, default=None,
                   help="steps (default 500 packing, 300 impact)")
    p.add_argument("--seed", type=int, default=1, help="packing seed (default 1)")
    p.add_argument("--tol", type=float, default=DEFAULT_TOL,
                   help=f"mode (a) bound on the max relative force difference (default {DEFAULT_TOL:g})")
    p.add_argument("--tol-free", type=float, default=None,
                   help=f"mode (b) bound on max |dx|/a_min over the first {FREE_STEPS} steps "
                        "(default: the bound implied by --tol)")
    p.add_argument("--dt-factor", type=float, default=1.0,
                   help="dt in units of Params.recommended_dt of the lightest pair (default 1)")
    p.add_argument("--unloading", choices=("linear", "sqrt"), default="linear",
                   help="k2 rule (default linear)")
    p.add_argument("--agitation", type=float, default=2.0,
                   help="packing: rms grain speed in units of v_p (default 2)")
    p.add_argument("--friction", action="store_true",
                   help="packing: tangential friction, spinning grains; torques are compared "
                        "too")
    p.add_argument("--chi", type=float, default=2.0, help="impact: approach speed / v_p (default 2)")
    p.add_argument("--adhesion", choices=("reversible", "jumpin", "none"), default="reversible",
                   help="impact: adhesion mode (default reversible)")
    p.add_argument("--frozen", action="store_true", help="impact: grain 2 held fixed")
    p.add_argument("--radius2", type=float, default=None, help="impact: radius of grain 2 in m (default 0.8e-3)")
    p.add_argument("--keep", metavar="DIR", default=None, help="keep data file and dumps here")
    p.add_argument("--json", action="store_true", help="print the numbers as one JSON line last")
    from ..cli.common import guarded  # noqa: PLC0415 - cli imports this module

    p.set_defaults(func=guarded(_main))
