"""LAMMPS (``pair_style gran/luding``) against the NumPy reference engine, step by step.

``crosscheck(scene="impact" | "packing" | "box", ...)`` runs one scene in LAMMPS and in
:class:`mesocontact.engines.reference.ReferenceEngine` from bit-identical initial states
and compares them in two ways:

(a) **synchronised**: LAMMPS runs once (a single ``run S``, so nothing perturbs
    it) and dumps its state at every step at full precision (``%.17g``
    round-trips a double exactly): per atom ``x v f``, per pair (``compute
    pair/local p1 p2 p3 p4`` with ``property/local patom1 patom2``) the overlap,
    the history ``dmax``, ``k2`` and the branch.  For each step n -> n+1 the
    reference rebuilds the state LAMMPS's force evaluation saw, exactly as
    ``fix nve/sphere`` formed it (docs/model.md sec. 8):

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
      the step, not as stored); with rolling and twisting resistance
      (``rolling=True``) their springs likewise;

    then calls :meth:`ReferenceEngine.evaluate` and compares its forces (and
    with friction its torques) with LAMMPS's ``f_{n+1}`` (``T_{n+1}``) and its
    new history with LAMMPS's ``dmax_{n+1}``.  With rolling or twisting
    resistance it also replays what ``compute pair/local`` does at the end of
    the step (:mod:`mesocontact.scenes.crosscheck_resistance`) and compares
    the rolling and twisting torques p11-p14 pair by pair.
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

Scenes (SI units; built in :mod:`mesocontact.scenes.crosscheck_scenes`):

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
  ``rolling=True`` adds rolling and twisting resistance (docs/model.md
  sec. 12) as well: contacts hold and sit on each of the three limits
  (counted; a limit never reached, or always, is a failure when branches are
  required).
* ``impact``: two grains (types 1 and 2, unequal radii by default; optionally a
  frozen partner) collide head-on with adhesion and damping at chi = 2, through
  every branch.
* ``box``: the two frictional species of the packing, spinning and agitated,
  poured (with gravity) onto a floor between two side walls (periodic along
  the third axis) under a slowly descending, shearing lid: four
  ``fix wall/gran/luding`` planes (sticky, plastic, damped, frictional, with
  adhesion beyond contact; reversible or jump-in).  Besides forces and torques,
  each wall fix's per-grain ``contacts`` array (delta, dmax, k2, branch, fn) and
  its global vector (the force on the wall) and energy are compared every step
  (:mod:`mesocontact.scenes.crosscheck_walls`), and wall contacts must visit
  every branch too.  ``rolling=True`` gives the grains and the walls rolling
  and twisting resistance.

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

from ...engines.threads import SERIAL, thread_count
from ...timestep import check_time_step, warn_once
from .crosscheck_resistance import pair_local_difference, resistance_torques
from .crosscheck_scenes import Scene, _run_lammps, box_scene, impact_scene, packing_scene
from .crosscheck_walls import WallCheck, WallTally
from .crosscheck_walls import relative as _relative

__all__ = ["CrosscheckReport", "crosscheck", "format_report"]

SCENES = ("impact", "packing", "box")
BRANCH_NAMES = {1: "loading", 2: "k2", 3: "tensile", 4: "non-contact", 5: "dmax>delta_p"}
LIMIT = 5                      # pseudo branch code: dmax beyond delta_p (kp limit branch)
DEFAULT_TOL = 1e-10            # mode (a) pass criterion, relative force difference
FREE_STEPS = 10                # mode (b) is bounded over this many first steps


# ------------------------------------------------------------------------- reference
def _reference(scene, run):
    from ...engines.reference import ReferenceEngine  # noqa: PLC0415

    periodic = [tuple(b) if p else None for b, p in zip(scene.box, scene.periodic)]
    return ReferenceEngine(run.x[0], run.v[0], run.radius, run.rmass, scene.params, scene.dt,
                           ids=scene.ids, types=scene.types,
                           box=periodic if any(scene.periodic) else None,
                           frozen=scene.frozen, skin=scene.skin,
                           omega=run.omega[0] if scene.friction else None,
                           walls=scene.walls, gravity=scene.gravity)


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
    walls: WallCheck | None = None
    # with rolling or twisting resistance: per step, pair/local p11-p14 against the
    # reference's end-of-step evaluation over the step's largest such torque; and
    # contact pair-steps below / on each limit {"rolling": (held, on limit), ...}
    rel_pair_local: np.ndarray | None = None
    limits: dict = field(default_factory=dict)
    in_range: int = 0           # pair-steps in range (contact or adhesion) in either engine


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
                                    "trel", "plrel")}
    stick = slip = 0
    resist = scene.resistance
    limits = {k: [0, 0] for k in ("rolling", "twisting")} if resist else {}
    contacts = np.zeros(S, np.int64)
    blmp = dict.fromkeys(range(1, 6), 0)
    bref = dict.fromkeys(range(1, 6), 0)
    bpairs = {k: set() for k in range(1, 6)}
    bmis = {}
    mismatch = 0
    near = 0
    in_range = 0
    hist = {}                               # LAMMPS's stored history before step 1: empty
    touched = {}                            # jump-in flags, propagated from LAMMPS overlaps
    # friction: the springs are carried by the reference from its own previous
    # evaluation (pair/local's p8-p10 are re-evaluated at the end of the step,
    # with the full-step velocity in the damped Coulomb limit: not the stored xi)
    xi, roll, twist = {}, {}, {}
    walls = WallTally(scene, run, S) if scene.walls else None
    wkw = {}
    for n in range(S):
        vh = run.v[n] + dtfm[:, None] * run.f[n]
        vh[scene.frozen] = 0.0
        x1 = run.x[n + 1]
        out["rec"][n] = np.max(np.abs(_min_image(x1 - (run.x[n] + scene.dt * vh), scene)))
        if walls is not None:
            # the evaluation of step n+1 places moving walls at step n+1
            wkw = dict(step=n + 1, wall_history=walls.history())
        if fric:
            wh = run.omega[n] + dtirot[:, None] * run.torque[n]
            wh[scene.frozen] = 0.0
            ev = ref.evaluate(x1, vh, hist, update=True, omega=wh,
                              xi=xi, roll=roll, twist=twist, **wkw)
            dT = np.sqrt(np.max(np.sum((ev.torques - run.torque[n + 1]) ** 2, axis=1)))
            ft = [np.linalg.norm(ev.ft, axis=1)] if ev.ft is not None else []
            if ev.walls is not None and ev.walls.ft is not None:
                ft.append(np.linalg.norm(ev.walls.ft, axis=2).ravel())
            ts = max(float(np.max(f, initial=0.0)) for f in ft) * float(run.radius.max())
            ts = max([ts] + resistance_torques(ev))
            out["trel"][n] = _relative(dT, ts)
            if ev.slip is not None:
                contact = ev.delta > 0.0
                slip += int(np.count_nonzero(ev.slip & contact))
                stick += int(np.count_nonzero(~ev.slip & contact))
                for name, on in (("rolling", ev.roll_slip), ("twisting", ev.twist_slip)):
                    if on is not None:
                        limits[name][0] += int(np.count_nonzero(~on & contact))
                        limits[name][1] += int(np.count_nonzero(on & contact))
        else:
            ev = ref.evaluate(x1, vh, hist, update=True, **wkw)
        dF = np.sqrt(np.max(np.sum((ev.forces - run.f[n + 1]) ** 2, axis=1)))
        fs = float(np.max(np.abs(ev.f), initial=0.0))
        if walls is not None:
            fs = max(fs, float(np.max(np.abs(ev.walls.fn), initial=0.0)))
            walls.add(n, ev, fs)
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
        in_range += len(lkey) + len(only_r)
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
        if fric and ev.xi_new is not None:
            xi, roll, twist = ev.xi_new, ev.roll_new or {}, ev.twist_new or {}
        if resist:
            # what compute pair/local reported at the end of step n+1 (single())
            out["plrel"][n] = pair_local_difference(
                ref, scene, loc[keep][o], lkey, x1, (run.v[n + 1], run.omega[n + 1]), (vh, wh),
                hist, dict(xi=xi, roll=roll, twist=twist,
                           **(dict(step=n + 1) if walls is not None else {})))
    return _Sync(out["rel"], out["abs"], out["fs"], out["dma"], out["dmr"], out["dla"], out["k2r"],
                 out["rec"], contacts, mismatch, blmp, bref, {k: len(v) for k, v in bpairs.items()},
                 bmis, near, time.perf_counter() - t0,
                 out["trel"] if fric else None, stick, slip,
                 walls.result() if walls is not None else None,
                 out["plrel"] if resist else None, {k: tuple(v) for k, v in limits.items()},
                 in_range)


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
    kp = max([kp] + [w.params.kp for w in scene.walls])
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
    tangential force times the largest radius, or the largest rolling or
    twisting torque if larger) and the contact pair-steps that
    ``stick`` and ``slip`` (None, 0, 0 without friction); with rolling or
    twisting resistance ``max_rel_pair_local`` (a pass criterion: ``compute
    pair/local`` p11-p14 against the reference's replay of ``single()``, over
    the step's largest such torque) and ``limits``, the contact pair-steps
    ``{"rolling": (held, on the limit), "twisting": (...)}``; with walls
    ``walls``, the :class:`~mesocontact.scenes.crosscheck_walls.WallCheck`
    (None without walls). Mode (b):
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
    walls: WallCheck | None = None
    max_rel_pair_local: float | None = None
    rel_pair_local: np.ndarray | None = field(default=None, repr=False)
    limits: dict = field(default_factory=dict)
    pairs_compared: int = 0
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
            max_rel_pair_local=self.max_rel_pair_local, pairs_compared=self.pairs_compared,
            limits={k: dict(held=v[0], on_limit=v[1]) for k, v in self.limits.items()},
            walls=None if self.walls is None else self.walls.to_dict(BRANCH_NAMES),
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
               tol_free=None, require_branches=None, keep=None, threads=SERIAL, **scene_kw):
    """Run a scene in LAMMPS and in the reference engine; compare both modes.

    Parameters
    ----------
    scene : {"packing", "impact", "box"} or Scene
    n : int, optional
        Number of grains of the packing or the box (default 300; ignored for
        impact).
    steps : int, optional
        Steps of the single LAMMPS run (default 500 packing and box, 300
        impact).
    seed : int
        Packing (box) seed.
    tol : float
        Mode (a) tolerance on the max relative force difference.
    tol_free : float, optional
        Mode (b) bound on max |dx| / a_min over the first 10 steps; default: the
        bound implied by ``tol`` (see :func:`_free_bound`; ~1e-12 for the scenes).
    require_branches : bool, optional
        Fail if a branch (1-4 or dmax > delta_p) was never visited in LAMMPS
        (by pairs, and with walls by wall contacts); default True for the
        packing and the box, False for the impact.
    keep : str, optional
        Directory in which to keep the LAMMPS data file and dumps.
    threads : int
        OpenMP threads of the LAMMPS run; default 1, since the reference
        engine sums each grain's forces in the order of LAMMPS's serial loop
        (the free run is then bit for bit the same over its first steps);
        threads sum in another order, a round-off the free run grows
        (:mod:`mesocontact.engines.threads`).
    **scene_kw
        Passed to :func:`packing_scene`, :func:`impact_scene` or
        :func:`box_scene` (which always has friction); ``rolling=True``
        (packing, box) adds rolling and twisting resistance.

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
        if scene_kw.pop("friction", False) or scene_kw.pop("rolling", False):
            raise ValueError("friction and rolling apply to the packing and box scenes (the "
                             "impact is head-on: no tangential motion, no rotation)")
        sc = impact_scene(**scene_kw)
    elif scene == "box":
        if not scene_kw.pop("friction", True):
            raise ValueError("friction=False: the box scene always has friction (its grains "
                             "and walls are frictional)")
        sc = box_scene(300 if n is None else n, seed, **scene_kw)
    else:
        raise ValueError(f"scene must be one of {SCENES} or a Scene, got {scene!r}")
    steps = (300 if sc.name == "impact" else 500) if steps is None else int(steps)
    if steps < 1:
        raise ValueError(f"steps ({steps}) must be >= 1")
    if require_branches is None:
        require_branches = sc.name in ("packing", "box")

    threads = thread_count(threads)
    with warn_once():     # checked before LAMMPS runs; the reference engines check again
        warned = check_time_step(sc.dt, sc.contacts(), where="crosscheck")
        if keep:
            os.makedirs(keep, exist_ok=True)
            run = _run_lammps(sc, steps, keep, timestep_warned=warned, threads=threads)
        else:
            with tempfile.TemporaryDirectory(prefix="mesocontact-crosscheck-") as tmp:
                run = _run_lammps(sc, steps, tmp, timestep_warned=warned, threads=threads)
        sync = _synchronised(sc, run, steps)
        free = _free_running(sc, run, steps)
    if tol_free is None:
        tol_free = _free_bound(sc, run, sync, FREE_STEPS, tol) / float(run.radius.min())

    names = BRANCH_NAMES
    speed = float(np.max(np.linalg.norm(run.v[0], axis=1)))
    rep = CrosscheckReport(
        scene=sc.name, n=sc.n, steps=steps, dt=sc.dt,
        seed=seed if sc.name in ("packing", "box") else None,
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
        stick=sync.stick, slip=sync.slip, rel_torque=sync.rel_torque, walls=sync.walls,
        max_rel_pair_local=None if sync.rel_pair_local is None
        else float(np.max(sync.rel_pair_local)),
        rel_pair_local=sync.rel_pair_local, limits=sync.limits, pairs_compared=sync.in_range,
        length_scale=float(run.radius.min()), speed_scale=speed if speed > 0 else 1.0,
        seconds=dict(lammps=run.seconds, synchronised=sync.seconds, free=free.seconds),
        info=dict(sc.info))
    if not rep.max_rel_force <= tol:
        rep.failures.append(f"mode (a): max relative force difference {rep.max_rel_force:.3g} "
                            f"> tol {tol:g}")
    if rep.max_rel_torque is not None and not rep.max_rel_torque <= tol:
        rep.failures.append(f"mode (a): max relative torque difference {rep.max_rel_torque:.3g} "
                            f"> tol {tol:g}")
    if rep.max_rel_pair_local is not None and not rep.max_rel_pair_local <= tol:
        rep.failures.append(f"mode (a): max relative pair/local p11-p14 difference "
                            f"{rep.max_rel_pair_local:.3g} > tol {tol:g}")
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
    if require_branches:
        for name, (held, on) in rep.limits.items():
            if not (held and on):
                rep.failures.append(f"{name} resistance: contact pair-steps held {held}, on the "
                                    f"limit {on}: both must occur")
    if rep.walls is not None:
        rep.failures += rep.walls.failures(tol, require_branches, BRANCH_NAMES)
    if _nothing_compared(rep):
        rep.failures.append(f"nothing was compared: no pair in range and no wall contact in "
                            f"any of the {steps} steps (the grains never met: more steps, or "
                            "a larger chi or agitation)")
    rep.seconds["total"] = time.perf_counter() - t_all
    return rep


def _nothing_compared(rep):
    """True when no force could differ: every step's comparison was of zero
    forces, so a small difference proves nothing."""
    walls = 0 if rep.walls is None else int(np.sum(rep.walls.contacts))
    return rep.pairs_compared == 0 and walls == 0


# ------------------------------------------------------------------------ text report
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
    if rep.max_rel_pair_local is not None:
        held = ", ".join(f"{k} held {v[0]}, on the limit {v[1]}" for k, v in rep.limits.items())
        lines.append(f"  rolling/twisting: pair/local p11-p14 max |d|/max = "
                     f"{rep.max_rel_pair_local:.3e}; contact pair-steps {held}")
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
    if rep.walls is not None:
        lines += [""] + rep.walls.format_lines(BRANCH_NAMES)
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
