"""Uniaxial confined compaction of sticky grains in a cylindrical die, loaded and unloaded.

The bench test of cohesive powders and tablets: grains poured under gravity into
a die (``fix wall/gran/luding`` ``zcylinder R`` side wall and ``zplane 0 NULL``
floor) settle; a piston (``zplane NULL v_mc_top``, an equal-style variable)
comes down at constant speed until its stress reaches a target, then goes back
up until it loses contact. :func:`die_input` writes the LAMMPS input of the
pour, :func:`die` runs the whole test in-process and returns the stress-strain
loop, the wall forces and the contact state at the peak as plain numbers and
numpy arrays. Grains, contact, walls and time step:
:mod:`mesocontact.scenes.many_grains`. The plot lives in
:mod:`mesocontact.plots.packing`, the command line in :mod:`mesocontact.cli.die`;
the plain-LAMMPS version of the same scene is ``examples/in.die``.

Forces: ``F_floor``, ``F_piston`` and ``F_side`` are the z components of the
forces the grains exert on the walls (LAMMPS: ``f_mc_floor[3]``,
``f_mc_piston[6]``, ``f_mc_side[3]``), averaged over each sample window.
Momentum of the grains gives, exactly,

    F_floor + F_piston + F_side + M g = -M (v_cm,z(end) - v_cm,z(start)) / T,

and in the quasi-static state the right-hand side is small: the force balance.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ...engines.threads import thread_count
from .many_grains import GRAVITY, _atoms, _pairs, _Pour, _progress, _settle, _sphere_volume

__all__ = ["DieConfig", "DieResult", "die_input", "die"]


@dataclass(frozen=True)
class DieConfig(_Pour):
    """Confined (oedometric) compaction of sticky grains in a cylindrical die.

    Grains and pour: :class:`_Pour` (drag-limited deposition, friction
    mu = 0.5); sticky by default (Bo = 5, kc = beta k1 with beta = 1, the
    paper's value). The die: a cylinder of radius ``die_radius`` a0 about the
    z axis on a floor at z = 0. The walls (floor, side, piston) have the
    grains' law without adhesion (kc = 0, no fa: a die the powder does not
    stick to) and with friction ``wall_mu`` (0: a lubricated die, no
    ``tangential`` words in the wall fixes).

    The test: the piston starts ``piston_gap`` a0 above the highest grain
    (height H0) and moves down at ``piston_speed`` (m/s) until the piston
    stress F_piston / (pi R^2) (averaged over a sample window) reaches
    ``target_stress`` (Pa), or the strain ``max_strain``; then it moves up at
    the same speed until no grain touches it. A sample is the average over
    ``sample_travel`` a0 of piston travel. After the piston has left, the
    bed relaxes until its kinetic energy per grain is below ``ke_tol m0 g d0``
    again, for at most ``relax_time`` s (a grain rolling round the foot of a
    frictionless die never stops: the law has no rolling resistance,
    docs/model.md sec. 12), and its height gives the irreversible strain.

    Quasi-static: the inertial number I = (v/H0) d sqrt(rho/sigma) is
    about 1e-3 at the default speed at a few kPa; the kinetic/recoverable
    energy ratio at the peak (measured 2e-3) is reported and a warning given
    above 1e-2.
    """

    bond: float = 5.0
    beta: float = 1.0
    n: int = 300
    die_radius: float = 5.0
    wall_mu: float = 0.0
    target_stress: float = 5000.0
    piston_speed: float = 0.03
    sample_travel: float = 0.1
    piston_gap: float = 0.05
    max_strain: float = 0.8
    relax_time: float = 0.05

    def __post_init__(self):
        super().__post_init__()
        if not (math.isfinite(self.die_radius) and self.die_radius >= 3.0):
            raise ValueError(f"die_radius ({self.die_radius!r}) must be >= 3 (in mean radii a0)")
        if not (self.wall_mu >= 0.0 and math.isfinite(self.wall_mu)):
            raise ValueError(f"wall_mu ({self.wall_mu!r}) must be a finite number >= 0")
        for name in ("target_stress", "piston_speed", "sample_travel", "piston_gap",
                     "relax_time"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} ({v!r}) must be a finite number > 0")
        if not (0.0 < self.max_strain < 1.0):
            raise ValueError(f"max_strain ({self.max_strain!r}) must be in (0, 1)")

    # geometry -----------------------------------------------------------
    @property
    def cylinder_radius(self) -> float:
        """R = die_radius a0, m."""
        return self.die_radius * self.radius

    @property
    def area(self) -> float:
        """Piston area pi R^2, m^2."""
        return math.pi * self.cylinder_radius ** 2

    @property
    def _amax(self) -> float:
        return self.radius * (1 + self.polydispersity)

    @property
    def column_area(self) -> float:
        return math.pi * (self.cylinder_radius - 1.05 * self._amax) ** 2

    @property
    def insert_zlo(self) -> float:
        return 1.1 * self._amax

    # walls --------------------------------------------------------------
    @property
    def wall(self):
        """Law of floor, side wall and piston: the grains' without adhesion, friction wall_mu."""
        return self.wall_params(mu=self.wall_mu, sticky=False)

    @property
    def wall_contacts(self) -> tuple:
        return (self.wall,)

    @property
    def settle_rotation(self) -> bool:
        return self.wall_mu > 0.0

    # the piston ---------------------------------------------------------
    @property
    def max_piston_speed(self) -> float:
        """Fastest piston the scene resolves, m/s: 0.05 a0 sqrt(kp/m0).

        A grain struck by the piston at speed v sinks into it by about
        v sqrt(m0/kp) (elastic on the stiffest branch); this keeps that below
        5 % of a0, whatever the time step. Faster pistons throw grains through
        the walls (LAMMPS: "Lost atoms"; seen from about 3 times this speed)."""
        return 0.05 * self.radius * math.sqrt(self.kp / self.mass)

    @property
    def sample_steps(self) -> int:
        """Steps of one sample window: ``sample_travel`` a0 of piston travel."""
        return max(1, int(round(self.sample_travel * self.radius / (self.piston_speed * self.dt))))


def die_input(cfg: DieConfig) -> str:
    """LAMMPS input of the pour into the die, up to (not including) the first ``run``.

    Non-periodic box around the die; floor ``mc_floor`` (``zplane 0 NULL``)
    and side wall ``mc_side`` (``zcylinder R``), both with ``fix_modify energy
    yes``; grains (type 1, group ``grains``) created at random without overlap
    in a cylindrical column at volume fraction ``insert_fraction``, at rest.
    Defines ``v_mc_kepg`` (settling), ``c_mc_pe`` (pe, walls included), ``v_mc_vcmz`` (the
    grains' centre-of-mass velocity along z) and the contact computes
    ``mc_pairs`` (delta dmax k2) and ``mc_ids`` (atom IDs) with ``cutoff radius``.
    """
    a0, R = cfg.radius, cfg.cylinder_radius
    zlo, zhi = cfg.insert_zlo, cfg.insert_zlo + cfg.insert_height
    side = R + 2 * a0
    wall = cfg.wall.pair_coeff()
    lines = cfg._common_lines("f f f") + [
        f"region mc_box block {-side!r} {side!r} {-side!r} {side!r} {-2 * a0!r} "
        f"{zhi + 4 * a0!r} units box",
        "create_box 1 mc_box",
        f"region mc_column cylinder z 0 0 {R - 1.05 * cfg._amax!r} {zlo!r} {zhi!r} units box",
        *cfg._grain_lines("mc_column", 2.0 * cfg._amax),
        "group grains type 1",
        *cfg._pair_lines(),
        f"neighbor {0.2 * a0!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        f"fix mc_floor grains wall/gran/luding {wall} zplane 0.0 NULL",
        f"fix mc_side grains wall/gran/luding {wall} zcylinder {R!r}",
        "fix_modify mc_floor energy yes",
        "fix_modify mc_side energy yes",
        *cfg._motion_lines(),
        "compute mc_pe all pe",
        "variable mc_vcmz equal vcm(grains,z)",
        "compute mc_pairs all pair/local p1 p2 p3 cutoff radius",
        "compute mc_ids all property/local patom1 patom2 cutoff radius",
        "thermo_style custom step atoms c_mc_ke c_mc_erot v_mc_kepg",
        "thermo_modify lost error norm no",
    ]
    return "\n".join(lines) + "\n"


#: what mc_avg averages, in its order
_AVERAGED = ("floor", "piston", "side", "ke", "erot", "pe", "contacts", "top")


def _piston_lines(cfg: DieConfig, z0: float, step0: int) -> list[str]:
    """The piston, starting at z0 at step0 and moving down, and the sample averages."""
    n = cfg.sample_steps
    return [
        *(["unfix mc_drag"] if cfg.drag is not None else []),
        f"variable mc_top equal {z0!r}-{cfg.piston_speed * cfg.dt!r}*(step-{step0})",
        f"fix mc_piston grains wall/gran/luding {cfg.wall.pair_coeff()} zplane NULL v_mc_top",
        "fix_modify mc_piston energy yes",
        f"fix mc_avg grains ave/time 1 {n} {n} f_mc_floor[3] f_mc_piston[6] f_mc_side[3] "
        "c_mc_ke c_mc_erot c_mc_pe f_mc_piston[7] v_mc_top",
    ]


@dataclass
class DieResult:
    """The stress-strain loop of :func:`die` and the wall forces along it (SI).

    Per sample (window averages): ``strain`` = (H0 - z_piston)/H0,
    ``stress`` = F_piston / (pi R^2), the z forces on the walls, the grains'
    inertia M (v_cm,z(end) - v_cm,z(start))/T, the kinetic / recoverable
    energy ratio (ke + erotate)/pe, the contacts on the piston; ``loading``
    marks the loading branch.
    """

    config: DieConfig
    strain: np.ndarray
    stress: np.ndarray             # Pa
    loading: np.ndarray            # bool
    floor_force: np.ndarray        # N, z component, grains on floor (< 0: pushed down)
    piston_force: np.ndarray       # N, z component, grains on piston (> 0: pushed up)
    side_force: np.ndarray         # N, z component, grains on the side wall (friction)
    inertia: np.ndarray            # N
    ke_ratio: np.ndarray           # (ke + erotate) / pe
    piston_contacts: np.ndarray
    mass: float                    # kg, all grains
    height0: float                 # H0, m: highest grain top before loading
    height_final: float            # highest grain top after unloading and relaxing, m
    peak_stress: float
    peak_strain: float
    reached_target: bool
    irreversible_strain: float     # 1 - height_final / H0
    release_strain: float          # strain where the unloading stress falls to 0
    limit_fraction: float          # grain-grain contacts with k2 == kp at the peak
    coordination: float            # grain-grain contacts per grain at the peak
    work_loading: float            # J, piston work on the grains while loading
    work_unloading: float          # J, returned by the grains while unloading
    final_floor_force: float       # N, z, after relaxing (piston gone)
    final_side_force: float        # N, z, after relaxing
    final_ke: float                # KE per grain / (m0 g d0) after relaxing
    final_settled: bool            # final_ke < ke_tol within relax_time
    settled: bool                  # the pour settled before the piston came down
    pour_time: float               # simulated time of the pour, s
    steps: int
    wall_time: float
    threads: int                   # OpenMP threads of the LAMMPS run
    solid_volume: float = field(repr=False, default=0.0)   # m^3

    @property
    def weight(self) -> float:
        """M g, N."""
        return self.mass * GRAVITY

    @property
    def balance(self) -> np.ndarray:
        """F_floor + F_piston + F_side + M g per sample, N (-inertia: momentum)."""
        return self.floor_force + self.piston_force + self.side_force + self.weight

    @property
    def peak(self) -> int:
        """Index of the last loading sample."""
        return int(np.flatnonzero(self.loading)[-1])

    def packing_fraction(self, strain) -> float:
        """Solid fraction V_s / (pi R^2 H) of the bed at a piston strain."""
        return self.solid_volume / (self.config.area * self.height0 * (1.0 - strain))

    def summary(self) -> dict:
        c = self.config
        k, load = self.peak, self.loading
        branch = lambda m: dict(strain=self.strain[m], stress=self.stress[m])  # noqa: E731
        return dict(
            command="die", n=c.n, bond=c.bond, beta=c.beta, mu=c.mu, wall_mu=c.wall_mu,
            seed=c.seed, die_radius=c.die_radius, fa=c.fa, kca=c.kca,
            pair_coeff=c.params.pair_coeff(), wall_coeff=c.wall.pair_coeff(), dt=c.dt,
            target_stress=c.target_stress, piston_speed=c.piston_speed,
            reached_target=self.reached_target, height0=self.height0,
            height_final=self.height_final, peak_stress=self.peak_stress,
            peak_strain=self.peak_strain, irreversible_strain=self.irreversible_strain,
            release_strain=self.release_strain, limit_fraction=self.limit_fraction,
            coordination=self.coordination, weight=self.weight,
            packing_fraction=dict(start=self.packing_fraction(0.0),
                                  peak=self.packing_fraction(self.peak_strain),
                                  final=self.packing_fraction(self.irreversible_strain)),
            peak_forces=dict(floor=self.floor_force[k], piston=self.piston_force[k],
                             side=self.side_force[k], balance=self.balance[k],
                             inertia=self.inertia[k]),
            ke_ratio_peak=self.ke_ratio[k], work_loading=self.work_loading,
            work_unloading=self.work_unloading, final_floor_force=self.final_floor_force,
            final_side_force=self.final_side_force, final_ke=self.final_ke,
            final_settled=self.final_settled,
            loading=branch(load), unloading=branch(~load), settled=self.settled,
            pour_time=self.pour_time, steps=self.steps, wall_time=self.wall_time,
            threads=self.threads)


def _release_strain(strain, stress):
    """Strain where the unloading stress first falls to 0 (linear interpolation)."""
    hit = np.flatnonzero(stress <= 0.0)
    if not hit.size:
        return math.nan
    k = hit[0]
    if k == 0:
        return float(strain[0])
    s0, s1 = stress[k - 1], stress[k]
    return float(strain[k - 1] + (strain[k] - strain[k - 1]) * s0 / (s0 - s1))


def _work(strain, stress, area, h0):
    """|integral of F dz| along a branch (trapezoids), J."""
    return float(abs(np.trapezoid(stress, strain)) * area * h0)


def die(cfg: DieConfig | None = None, *, progress=False, log=None, threads=None,
        **overrides) -> DieResult:
    """Pour, settle, load to ``target_stress`` with the piston, unload, relax.

    Strain and heights: H0 is the highest grain top after the pour (where the
    piston first touches); a sample's strain is (H0 - z)/H0 with z the
    piston's mean position over the window. ``irreversible_strain`` is
    1 - H_final/H0 with H_final the highest grain top after the piston has
    left and the bed has relaxed; ``release_strain`` is where the unloading
    curve reaches zero stress (the two agree within a sample's travel unless
    the bed springs back after release). At the peak (the last loading sample)
    the grain-grain contacts (compute pair/local p3 = k2) give the fraction on
    the limit branch, k2 == kp (dmax >= delta_p, eq. 11), as
    :func:`mesocontact.scenes.compaction.compact` counts.

    Warnings: if the target stress is not reached before ``max_strain``, if the
    kinetic/recoverable energy ratio at the peak exceeds 1e-2 (not
    quasi-static: lower ``piston_speed``), and whatever LAMMPS warns.

    ``threads``: OpenMP threads of the LAMMPS run; default one per 10,000
    grains up to the cores available (:mod:`mesocontact.engines.threads`);
    ``result.threads``.
    """
    from ...engines.lammps import lammps_session  # noqa: PLC0415

    if cfg is None:
        cfg = DieConfig(**overrides)
    elif overrides:
        cfg = replace(cfg, **overrides)
    threads = thread_count(threads, grains=cfg.n)
    t0 = time.perf_counter()
    n = cfg.sample_steps
    window = n * cfg.dt
    rows, loading, inertia = [], [], []
    with lammps_session(log=log, threads=threads) as lmp:
        lmp.commands_string(die_input(cfg))
        if lmp.get_natoms() != cfg.n:
            raise ValueError(f"random insertion created {lmp.get_natoms()} of {cfg.n} grains; "
                             "lower insert_fraction")
        settled, _, steps = _settle(lmp, cfg, progress)
        pour_steps = steps
        _, _, x, r = _atoms(lmp)
        mass = float(np.sum(lmp.numpy.extract_atom("rmass")[:cfg.n]))
        solid = float(_sphere_volume(r).sum())
        h0 = float(np.max(x[:, 2] + r))
        lmp.commands_list(_piston_lines(cfg, h0 + cfg.piston_gap * cfg.radius, steps))
        # fix ave/time closes its windows on multiples of n: run up to the next one
        align = (-steps) % n
        if align:
            lmp.command(f"run {align} post no")
            steps += align
        v_prev = float(lmp.extract_variable("mc_vcmz"))
        bar = _progress(None, "die (load, unload)", progress, "sample")
        phase, reached, peak_pairs = "load", False, None
        try:
            while True:
                lmp.command(f"run {n} pre {'no' if rows or align else 'yes'} post no")
                steps += n
                row = dict(zip(_AVERAGED, (lmp.extract_fix("mc_avg", 0, 1, i)
                                           for i in range(len(_AVERAGED)))))
                v_now = float(lmp.extract_variable("mc_vcmz"))
                rows.append(row)
                loading.append(phase == "load")
                inertia.append(mass * (v_now - v_prev) / window)
                v_prev = v_now
                stress = row["piston"] / cfg.area
                z = float(lmp.extract_variable("mc_top"))
                strain_now = (h0 - z) / h0
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{phase}: strain {strain_now:.3f}, {stress:.4g} Pa")
                if phase == "load" and (stress >= cfg.target_stress
                                        or strain_now >= cfg.max_strain):
                    reached = stress >= cfg.target_stress
                    peak_pairs = _pairs(lmp, 3)
                    lmp.command(f"variable mc_top equal {z!r}+"
                                f"{cfg.piston_speed * cfg.dt!r}*(step-{steps})")
                    phase = "unload"
                elif phase == "unload" and (lmp.extract_fix("mc_piston", 0, 1, 6) == 0
                                            or z > h0 + cfg.piston_gap * cfg.radius):
                    break
        finally:
            if bar is not None:
                bar.close()
        lmp.commands_list(["unfix mc_avg", "unfix mc_piston"])
        final_settled, final_ke, more = _settle(lmp, cfg, progress, min_time=0.0,
                                                max_time=cfg.relax_time, desc="relaxing")
        steps += more
        _, _, x, r = _atoms(lmp)
        h_final = float(np.max(x[:, 2] + r))
        final_floor = float(lmp.extract_fix("mc_floor", 0, 1, 2))
        final_side = float(lmp.extract_fix("mc_side", 0, 1, 2))

    a = {k: np.array([row[k] for row in rows], dtype=float) for k in _AVERAGED}
    load = np.array(loading)
    strain = (h0 - a["top"]) / h0
    stress = a["piston"] / cfg.area
    with np.errstate(divide="ignore", invalid="ignore"):
        ke_ratio = np.where(a["pe"] > 0, (a["ke"] + a["erot"]) / a["pe"], np.inf)
    k = int(np.flatnonzero(load)[-1])
    _, vals = peak_pairs
    limit = float(np.mean(vals[:, 2] >= cfg.kp * (1 - 1e-9))) if vals.shape[0] else 0.0
    if not reached:
        warnings.warn(f"die: the piston stress reached only {stress[k]:.4g} Pa of "
                      f"target_stress = {cfg.target_stress:.4g} Pa at strain max_strain = "
                      f"{cfg.max_strain}", RuntimeWarning, stacklevel=2)
    if ke_ratio[k] > 1e-2:
        warnings.warn(f"die: kinetic/recoverable energy ratio {ke_ratio[k]:.3g} at the peak "
                      "(> 1e-2): not quasi-static, lower piston_speed", RuntimeWarning,
                      stacklevel=2)
    # unloading: from the peak on
    un_strain = np.concatenate([strain[k:k + 1], strain[~load]])
    un_stress = np.concatenate([stress[k:k + 1], stress[~load]])
    return DieResult(
        config=cfg, strain=strain, stress=stress, loading=load,
        floor_force=a["floor"], piston_force=a["piston"], side_force=a["side"],
        inertia=np.array(inertia), ke_ratio=ke_ratio, piston_contacts=a["contacts"],
        mass=mass, height0=h0, height_final=h_final, peak_stress=float(stress[k]),
        peak_strain=float(strain[k]), reached_target=reached,
        irreversible_strain=1.0 - h_final / h0,
        release_strain=_release_strain(un_strain, un_stress),
        limit_fraction=limit, coordination=2.0 * vals.shape[0] / cfg.n,
        work_loading=_work(strain[load], stress[load], cfg.area, h0),
        work_unloading=_work(un_strain, un_stress, cfg.area, h0),
        final_floor_force=final_floor, final_side_force=final_side, final_ke=final_ke,
        final_settled=final_settled,
        settled=settled, pour_time=pour_steps * cfg.dt, steps=steps,
        wall_time=time.perf_counter() - t0, solid_volume=solid, threads=threads)
