"""Isotropic compaction of a sticky packing in a periodic box, loaded and unloaded.

:func:`compact_input` writes the LAMMPS input (a random gas, the contact, the
computes) and :func:`compact` shrinks the box in volume steps up to ``phi_max``
and back, recording the virial pressure and the contact state, returning plain
numbers and numpy arrays. Grains, contact, Bond number and time step:
:mod:`mesocontact.scenes.many_grains`. Plots live in :mod:`mesocontact.plots.packing`,
the command line in :mod:`mesocontact.cli.packing`; the plain-LAMMPS version of
the same scene is ``examples/in.compact``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ...engines.threads import thread_count
from .many_grains import _atoms, _Grains, _pairs, _progress, _sphere_volume

__all__ = ["CompactConfig", "CompactResult", "compact_input", "compact"]


@dataclass(frozen=True)
class CompactConfig(_Grains):
    """Isotropic compaction of a sticky packing in a periodic box (no gravity, no walls).

    The box shrinks affinely (``fix deform ... remap x``) in volume steps from
    ``phi_start`` to ``phi_max`` and back, ``dphi`` apart; each step deforms
    for ``deform_time`` and then relaxes at constant volume for
    ``relax_time`` (s), and the pressure is the virial pressure averaged over
    the second half of the relaxation. Frictionless by default (``mu = 0``):
    the irreversibility comes from the normal contact law alone.
    """

    beta: float = 1.0
    bond: float = 10.0
    phi_gas: float = 0.2          # random gas the grains start from
    phi_start: float = 0.50
    phi_max: float = 0.80
    dphi: float = 0.01
    deform_time: float = 2e-3
    relax_time: float = 6e-3

    def __post_init__(self):
        super().__post_init__()
        if not (0 < self.phi_gas <= 0.25 and self.phi_gas < self.phi_start < self.phi_max < 0.95):
            raise ValueError("need 0 < phi_gas <= 0.25 and phi_gas < phi_start < phi_max < 0.95")
        if not (0 < self.dphi < self.phi_max - self.phi_start):
            raise ValueError(f"dphi ({self.dphi!r}) must be in (0, phi_max - phi_start)")
        if not (self.deform_time > 0 and self.relax_time > 0):
            raise ValueError("deform_time and relax_time must be > 0")

    def box_length(self, phi) -> float:
        return (self.solid_volume / phi) ** (1.0 / 3.0)

    def schedule(self):
        """Target volume fractions: loading then unloading (phi_max once)."""
        k = int(math.floor((self.phi_max - self.phi_start) / self.dphi + 1e-9))
        up = self.phi_start + self.dphi * np.arange(k + 1)
        if up[-1] < self.phi_max - 1e-12:
            up = np.append(up, self.phi_max)
        return up, up[-2::-1]


def compact_input(cfg: CompactConfig) -> str:
    """LAMMPS input of the compaction up to the first ``run``: gas, contact, computes.

    Defines ``mc_press`` (virial pressure, Pa), ``mc_pairs`` (delta dmax) and
    ``mc_ids`` (patom1 patom2) with ``cutoff radius``.
    """
    a0 = cfg.radius
    L = cfg.box_length(cfg.phi_gas)
    lines = cfg._common_lines("p p p") + [
        f"region mc_box block 0 {L!r} 0 {L!r} 0 {L!r} units box",
        "create_box 1 mc_box",
        *cfg._grain_lines("NULL", 2.0 * a0 * (1 + cfg.polydispersity)),
        *cfg._pair_lines(),
        f"neighbor {0.2 * a0!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        "fix mc_nve all nve/sphere",
        f"timestep {cfg.dt!r}",
        "compute mc_press all pressure NULL virial",
        "compute mc_pairs all pair/local p1 p2 cutoff radius",
        "compute mc_ids all property/local patom1 patom2 cutoff radius",
        "variable mc_vol equal vol",
        "thermo_style custom step atoms ke c_mc_press vol",
        "thermo_modify norm no",
    ]
    return "\n".join(lines) + "\n"


def _jsonable(x):
    """Lists of floats with nan as None (strict JSON has no NaN)."""
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(x, dtype=float)]


@dataclass
class CompactResult:
    """Pressure and contact state along a compaction cycle."""

    config: CompactConfig
    phi: np.ndarray               # volume fraction at each volume step
    pressure: np.ndarray          # Pa
    loading: np.ndarray           # True on the loading branch
    limit_fraction: np.ndarray    # contacts with dmax >= delta_p, over all contacts
    coordination: np.ndarray      # contacts per grain
    mean_overlap: np.ndarray      # mean delta / a12 over contacts
    k_eff: np.ndarray             # 3 pi d0 (dP/dphi) / Z, N/m (nan where undefined)
    phi_onset: float              # loading: pressure rises through p_tol (for good)
    phi_residual: float           # unloading: pressure falls through p_tol
    phi_zero: float               # unloading: pressure falls through 0 (then tension)
    p_tol: float
    wall_time: float
    steps: int
    threads: int                  # OpenMP threads of the LAMMPS run

    def summary(self) -> dict:
        c = self.config
        load = self.loading
        return dict(
            command="compact", n=c.n, bond=c.bond, beta=c.beta, mu=c.mu, seed=c.seed,
            fa=c.fa, kca=c.kca, pair_coeff=c.params.pair_coeff(), dt=c.dt,
            phi_onset=_jsonable([self.phi_onset])[0],
            phi_residual=_jsonable([self.phi_residual])[0],
            phi_zero=_jsonable([self.phi_zero])[0], p_tol=self.p_tol,
            phi_start=c.phi_start, phi_max=c.phi_max,
            pressure_max=float(self.pressure.max()),
            limit_fraction_max=float(self.limit_fraction.max()),
            loading=dict(phi=_jsonable(self.phi[load]), pressure=_jsonable(self.pressure[load]),
                         limit_fraction=_jsonable(self.limit_fraction[load]),
                         coordination=_jsonable(self.coordination[load]),
                         k_eff=_jsonable(self.k_eff[load])),
            unloading=dict(phi=_jsonable(self.phi[~load]), pressure=_jsonable(self.pressure[~load]),
                           limit_fraction=_jsonable(self.limit_fraction[~load]),
                           coordination=_jsonable(self.coordination[~load]),
                           k_eff=_jsonable(self.k_eff[~load])),
            steps=self.steps, wall_time=self.wall_time, threads=self.threads)


def _crossing(f, p, level, k):
    """phi where p crosses ``level`` between points k and k + 1 (linear interpolation)."""
    return float(f[k] + (f[k + 1] - f[k]) * (level - p[k]) / (p[k + 1] - p[k]))


def _first_fall(f, p, level):
    """phi where the sequence p first falls to ``level`` or below (nan if never)."""
    hit = np.flatnonzero(p <= level)
    if not hit.size:
        return math.nan
    k = hit[0]
    return float(f[0]) if k == 0 else _crossing(f, p, level, k - 1)


def _effective_stiffness(phi, pressure, z, loading, d0):
    """Contact stiffness seen by the packing, ``k_eff = 3 pi d0 (dP/dphi) / Z``, N/m.

    For N grains of diameter d0 with Z contacts each, the virial pressure is
    P = phi Z f / (pi d0^2) (f: mean normal force); an affine compression
    dphi changes each overlap by d0 dphi / (3 phi), so dP = Z k dphi / (3 pi d0)
    for contacts of stiffness k. Non-affine relaxation makes k_eff smaller
    than the contact stiffness, but it moves from the plastic k1 towards the
    limit kp as contacts reach dmax >= delta_p. Centred differences along each
    branch; nan at the branch ends and where Z = 0.
    """
    out = np.full(phi.size, np.nan)
    for mask in (loading, ~loading):
        idx = np.flatnonzero(mask)
        for a, b, c in zip(idx[:-2], idx[1:-1], idx[2:]):
            if z[b] > 0 and phi[c] != phi[a]:
                out[b] = 3 * np.pi * d0 * (pressure[c] - pressure[a]) / (phi[c] - phi[a]) / z[b]
    return out


def compact(cfg: CompactConfig | None = None, *, progress=False, log=None, threads=None,
            **overrides) -> CompactResult:
    """Compress a sticky packing from ``phi_start`` to ``phi_max`` and unload it.

    Returns the pressure at each volume step and the contact state. The limit
    branch fraction is the share of contacts whose history overlap dmax
    (compute pair/local p2) has reached ``delta_p = kp/(kp-k1) phi_f a12``
    (eq. 11): those contacts un- and reload on kp, the stiffest branch.

    Irreversibility is read at one pressure level, ``p_tol`` = 1 % of the
    peak pressure (well above the +-50 Pa fluctuations of a sticky network of
    a few hundred grains near zero load): ``phi_onset`` is where the loading
    pressure rises through it for good, ``phi_residual`` where the unloading
    pressure first falls through it (linear interpolation between steps). The
    compacted packing stops carrying load at ``phi_residual > phi_onset``; below
    ``phi_zero`` (pressure through 0) it is held in tension by adhesion.

    ``threads``: OpenMP threads of the LAMMPS run; default one per 10,000
    grains up to the cores available (:mod:`mesocontact.engines.threads`);
    ``result.threads``.
    """
    from ...engines.lammps import lammps_session  # noqa: PLC0415

    if cfg is None:
        cfg = CompactConfig(**overrides)
    elif overrides:
        cfg = replace(cfg, **overrides)
    threads = thread_count(threads, grains=cfg.n)
    t0 = time.perf_counter()
    up, down = cfg.schedule()
    targets = np.concatenate([up, down])
    loading = np.concatenate([np.ones(up.size, bool), np.zeros(down.size, bool)])
    # every run is a whole number of half relaxations, so that fix ave/time
    # (whose output steps are multiples of `half` in absolute steps) closes
    # its average exactly at the end of each relaxation
    half = max(1, int(round(0.5 * cfg.relax_time / cfg.dt)))
    n_rel = 2 * half
    n_def = half * max(1, int(math.ceil(cfg.deform_time / cfg.dt / half)))
    n_gas = half * max(1, int(math.ceil(20 * cfg.deform_time / cfg.dt / half)))
    p = cfg.params
    phis, press, lim, coord, ovl = [], [], [], [], []
    steps = 0
    with lammps_session(log=log, threads=threads) as lmp:
        lmp.commands_string(compact_input(cfg))
        if lmp.get_natoms() != cfg.n:
            raise ValueError(f"random insertion created {lmp.get_natoms()} of {cfg.n} grains; "
                               "lower phi_gas")
        _, _, _, r = _atoms(lmp)
        solid = float(_sphere_volume(r).sum())
        radius_of = r  # id-sorted; ids are 1..n
        lmp.command(f"fix mc_pavg all ave/time 1 {half} {half} c_mc_press")
        lmp.command(f"thermo {n_rel}")
        # from the gas straight to phi_start (few contacts on the way)
        bar = _progress(targets.size + 1, "compaction", progress, "step")
        for k, target in enumerate(np.concatenate([[up[0]], targets])):
            vol = float(lmp.get_thermo("vol"))
            scale = float((solid / float(target) / vol) ** (1.0 / 3.0))
            ndef = n_def if k > 0 else n_gas
            lmp.command(f"fix mc_deform all deform 1 x scale {scale!r} y scale {scale!r} "
                        f"z scale {scale!r} remap x")
            lmp.command(f"run {ndef} post no")
            lmp.command("unfix mc_deform")
            lmp.command(f"run {n_rel} post no")
            steps += ndef + n_rel
            if bar is not None:
                bar.update(1)
            if k == 0:
                continue
            vol = float(lmp.get_thermo("vol"))
            phis.append(solid / vol)
            press.append(float(lmp.extract_fix("mc_pavg", 0, 0)))
            pair_ids, vals = _pairs(lmp)
            delta, dmax = vals[:, 0], vals[:, 1]
            if delta.size:
                ri = radius_of[pair_ids[:, 0] - 1]
                rj = radius_of[pair_ids[:, 1] - 1]
                a12 = 2 * ri * rj / (ri + rj)
                lim.append(float(np.mean(dmax >= p.delta_p(a12) * (1 - 1e-12))))
                ovl.append(float(np.mean(delta / a12)))
            else:
                lim.append(0.0)
                ovl.append(0.0)
            coord.append(2.0 * delta.size / cfg.n)
            if bar is not None:
                bar.set_postfix_str(f"phi = {phis[-1]:.3f}, P = {press[-1]:.3g} Pa")
        if bar is not None:
            bar.close()
    phi = np.array(phis)
    pressure = np.array(press)
    coordination_ = np.array(coord)
    p_tol = 1e-2 * float(pressure.max())
    lp, lf = pressure[loading], phi[loading]
    # onset: where the loading pressure rises through p_tol for good (a sticky
    # network at low density has small pressure fluctuations of either sign)
    below = np.flatnonzero(lp <= p_tol)
    if below.size == 0:
        onset = float(lf[0])
    elif below[-1] + 1 < lp.size:
        onset = _crossing(lf, lp, p_tol, below[-1])
    else:
        onset = math.nan
    # residual: where the unloading branch (from phi_max down) first falls
    # through p_tol; zero: through 0
    un_f = np.concatenate([lf[-1:], phi[~loading]])
    un_p = np.concatenate([lp[-1:], pressure[~loading]])
    residual = _first_fall(un_f, un_p, p_tol)
    zero = _first_fall(un_f, un_p, 0.0)
    return CompactResult(
        config=cfg, phi=phi, pressure=pressure, loading=loading,
        limit_fraction=np.array(lim), coordination=coordination_,
        mean_overlap=np.array(ovl), k_eff=_effective_stiffness(phi, pressure, coordination_,
                                                                loading, 2 * cfg.radius),
        phi_onset=onset, phi_residual=residual, phi_zero=zero, p_tol=p_tol,
        wall_time=time.perf_counter() - t0, steps=steps, threads=threads)
