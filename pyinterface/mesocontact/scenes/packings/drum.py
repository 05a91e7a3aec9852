"""A rotating drum of triangles: the dynamic angle of repose of sticky grains.

The drum is an STL mesh (:func:`mesocontact.meshes.drum`: a closed cylinder
about the y axis with a few lifters, faced inwards) turned by ``fix
wall/gran/luding ... mesh ... move rotate`` (docs/model.md sec. 11.1), partly
filled with the grains of :mod:`mesocontact.scenes.many_grains` (radius 1.1 mm
+- 10 %, friction mu = 0.5, reversible adhesion at Bond number Bo = fa/(m0 g)).
The drum's wall has the grains' law, adhesion included (the grains stick to it
as to each other).

The grains start as a random gas inside the drum's lifters and fall through a
drag (terminal speed ``drag_speed``, removed after ``drag_time``: no impact
deeper than the model is meant for) while the drum turns from t = 0 at period
T (Froude number ``Fr = Omega^2 R / g``, small: the rolling regime).  After
``spin_up`` turns the bed's state is measured for ``measure`` turns, every
``sample`` s:

- the angle: the azimuth of the bed's centre of mass about the axis, seen along
  +y, from straight down, positive in the sense of rotation.  For a bed whose
  free surface is a plane through a circular segment, the centre of mass lies on
  the segment's symmetry line, so this is the inclination of the free surface:
  the dynamic angle of repose;
- the torque the bed exerts on the drum about its axis (``f_ID[5]``), which the
  weight of the tilted bed balances: ``M g x_cm`` (a check of the angle);
- the grain-drum contacts (``f_ID[7]``).

:func:`drum` runs one Bond number; :func:`drum_sweep` several.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ...engines.processes import in_processes, process_count
from ...engines.threads import thread_count
from ...meshes import drum as drum_mesh
from ...meshes import write_stl
from .many_grains import GRAVITY, _Grains, _progress

__all__ = ["DrumConfig", "DrumResult", "drum", "drum_sweep"]


@dataclass(frozen=True)
class DrumConfig(_Grains):
    """The drum and the grains (SI; lengths of the drum in units of a0).

    ``drum_radius`` and ``drum_length`` (a0), ``facets`` around, ``lifters`` bars
    of ``lifter_height`` x ``lifter_width`` (a0); ``period`` of rotation (s);
    ``fill``: the grains' number ``n``; ``spin_up`` and ``measure`` in turns;
    ``sample`` (s) between samples.
    """

    n: int = 300
    mu: float = 0.5
    drum_radius: float = 18.0
    drum_length: float = 11.0
    facets: int = 60
    lifters: int = 4
    lifter_height: float = 2.0
    lifter_width: float = 2.0
    period: float = 1.0
    drag_time: float = 0.1
    drag_speed: float = 0.1
    spin_up: float = 0.4
    measure: float = 0.6
    sample: float = 0.005

    def __post_init__(self):
        super().__post_init__()
        for name in ("drum_radius", "drum_length", "period", "spin_up", "measure", "sample",
                     "drag_time", "drag_speed"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} ({v!r}) must be a finite number > 0")
        if not (isinstance(self.facets, (int, np.integer)) and self.facets >= 8):
            raise ValueError(f"facets ({self.facets!r}) must be an integer >= 8")
        if self.drum_radius <= self.lifter_height + 2.0:
            raise ValueError("drum_radius must exceed lifter_height + 2 grain radii")
        if self.drag_time >= self.spin_up * self.period:
            raise ValueError("drag_time must end before the measurement (spin_up turns)")

    @property
    def wall_contacts(self) -> tuple:
        return (self.params,)

    @property
    def froude(self) -> float:
        """Omega^2 R / g."""
        return (2 * math.pi / self.period) ** 2 * self.drum_radius * self.radius / GRAVITY

    def triangles(self):
        a0 = self.radius
        return drum_mesh(self.drum_radius * a0, self.drum_length * a0, self.facets,
                         lifters=self.lifters, lifter_height=self.lifter_height * a0,
                         lifter_width=self.lifter_width * a0)

    def lammps_input(self, stl: str) -> str:
        a0, R, L = self.radius, self.drum_radius * self.radius, self.drum_length * self.radius
        inner = R - (self.lifter_height + 1.5) * a0
        lines = self._common_lines("f f f") + [
            f"region mc_box block {-R - a0!r} {R + a0!r} {-a0!r} {L + a0!r} {-R - a0!r} "
            f"{R + a0!r} units box",
            "create_box 1 mc_box",
            # the gas: the lower part of the drum, inside the lifters' reach
            f"region mc_gas cylinder y 0 0 {inner!r} {1.2 * a0!r} {L - 1.2 * a0!r} units box",
        ] + self._grain_lines("mc_gas", 2.25 * a0) + self._pair_lines() + [
            f"neighbor {0.2 * a0!r} bin",
            "fix mc_nve all nve/sphere",
            f"fix mc_g all gravity {GRAVITY!r} vector 0 0 -1",
            f"fix mc_drum all wall/gran/luding {self.params.pair_coeff()} mesh {stl} "
            f"move rotate 0 0 0 0 1 0 {self.period!r}",
            f"timestep {self.dt!r}",
            "compute mc_xz all reduce ave x z",
            f"fix mc_drag all viscous {self.mass * GRAVITY / self.drag_speed!r}",
            "thermo_modify norm no",
        ]
        return "\n".join(lines) + "\n"


@dataclass
class DrumResult:
    """One drum run: samples of time, angle (deg), torque on the drum (N m), contacts,
    and the centre of mass (x, z); ``angle`` and ``angle_std`` over the measurement."""

    config: DrumConfig
    time: np.ndarray
    angle_series: np.ndarray
    torque: np.ndarray
    contacts: np.ndarray
    x_cm: np.ndarray
    z_cm: np.ndarray
    mass: float
    wall_time: float
    measured: np.ndarray = field(repr=False)
    threads: int = 1                 # OpenMP threads of the LAMMPS run

    @property
    def carried(self) -> bool:
        """The bed went round with the drum (its centre of mass passed the top, more
        than 150 degrees from straight down): no angle of repose."""
        return bool(np.max(np.abs(self.angle_series[self.measured])) > 150.0)

    @property
    def angle(self) -> float:
        """Mean angle over the measurement (deg); nan if the bed was carried round."""
        if self.carried:
            return float("nan")
        return float(np.mean(self.angle_series[self.measured]))

    @property
    def angle_std(self) -> float:
        return float(np.std(self.angle_series[self.measured]))

    @property
    def torque_balance(self) -> float:
        """Mean of (torque on the drum - M g x_cm) over the measurement, relative to
        M g R: the bed's weight balances the drum's torque (inertia aside)."""
        c = self.config
        weight_torque = self.mass * GRAVITY * self.x_cm
        scale = self.mass * GRAVITY * c.drum_radius * c.radius
        return float(np.mean((self.torque - weight_torque)[self.measured]) / scale)

    def summary(self) -> dict:
        c = self.config
        return dict(bond=c.bond, n=c.n, period=c.period, froude=c.froude,
                    angle_deg=None if self.carried else self.angle,
                    angle_std_deg=self.angle_std, carried=self.carried,
                    torque_balance=self.torque_balance,
                    contacts=float(np.mean(self.contacts[self.measured])),
                    wall_time=self.wall_time, threads=self.threads)


def drum(cfg: DrumConfig | None = None, *, progress=False, log=None, threads=None,
         **overrides) -> DrumResult:
    """Run the drum at one Bond number (``cfg`` or DrumConfig(**overrides)).

    ``threads``: OpenMP threads of the LAMMPS run (pair gran/luding/omp, fix
    wall/gran/luding/omp with the mesh); default one per 10,000 grains up to
    the cores available (:mod:`mesocontact.engines.threads`); ``result.threads``."""
    from ...engines.lammps import lammps_session  # noqa: PLC0415

    cfg = replace(cfg, **overrides) if cfg is not None else DrumConfig(**overrides)
    threads = thread_count(threads, grains=cfg.n)
    t0 = time.perf_counter()
    every = max(1, int(round(cfg.sample / cfg.dt)))
    nspin = int(math.ceil(cfg.spin_up * cfg.period / (every * cfg.dt)))
    nmeas = int(math.ceil(cfg.measure * cfg.period / (every * cfg.dt)))
    rows = []
    bar = _progress(nspin + nmeas, f"drum Bo={cfg.bond:g}", progress, "samples")
    with tempfile.TemporaryDirectory() as tmp:
        stl = os.path.join(tmp, "drum.stl")
        write_stl(stl, cfg.triangles(), binary=True)
        with lammps_session(log=log, threads=threads) as lmp:
            lmp.commands_string(cfg.lammps_input(stl))
            mass = float(np.sum(lmp.numpy.extract_atom("rmass")[:lmp.get_natoms()]))
            ndrag = int(math.ceil(cfg.drag_time / (every * cfg.dt)))
            for k in range(nspin + nmeas):
                if k == ndrag:
                    lmp.command("unfix mc_drag")
                lmp.command(f"run {every}" + (" pre no post no" if k and k != ndrag
                                              else " post no"))
                rows.append((lmp.get_thermo("time"), lmp.extract_compute("mc_xz", 0, 1)[0],
                             lmp.extract_compute("mc_xz", 0, 1)[1],
                             lmp.extract_fix("mc_drum", 0, 1, 4),
                             lmp.extract_fix("mc_drum", 0, 1, 6)))
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    r = np.array(rows)
    t, xc, zc, torque, contacts = r.T
    # seen along +y the drum turns from +z towards +x... the sense of rotation
    # about +y takes a point below the axis (z < 0) towards -x: count positive that way
    # unwrapped: a bed carried round by the drum turns past +-180 degrees
    angle = np.degrees(np.unwrap(np.arctan2(-xc, -zc)))
    measured = np.arange(len(t)) >= nspin
    return DrumResult(cfg, t, angle, torque, contacts, xc, zc, mass,
                      time.perf_counter() - t0, measured, threads)


def drum_sweep(bonds, cfg: DrumConfig | None = None, *, progress=False, log=None,
               threads=None, jobs=1, report=None, **overrides):
    """One drum run per Bond number (on ``threads``, as :func:`drum`); returns the
    list of DrumResult in the order of ``bonds``.

    ``jobs`` runs that many drums at once, each in a process of its own, as
    :func:`~mesocontact.scenes.packings.packing_sweep.pack_sweep` does (None:
    as many as the cores hold; the same results either way; progress bars
    only with one job); ``report(k, result)`` is called as drum k finishes;
    ``log`` is the LAMMPS log of the last one."""
    cfg = replace(cfg, **overrides) if cfg is not None else DrumConfig(**overrides)
    cfgs = [replace(cfg, bond=float(b)) for b in bonds]
    jobs = process_count(jobs, len(cfgs), thread_count(threads, "threads", grains=cfg.n))
    calls = [(c, progress and jobs == 1, log if k == len(cfgs) - 1 else None, threads)
             for k, c in enumerate(cfgs)]
    results = [None] * len(cfgs)
    for k, result in in_processes(_drum_one, calls, jobs,
                                  label=lambda k: f"drum Bo = {cfgs[k].bond:g}"):
        results[k] = result
        if report is not None:
            report(k, result)
    return results


def _drum_one(cfg, progress, log, threads):
    # module level: a worker process finds it by name
    return drum(cfg, progress=progress, log=log, threads=threads)