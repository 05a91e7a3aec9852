"""The time-stepping engines of one head-on impact, chosen by name.

:func:`impact_runner` turns an impact's geometry (a
:class:`~mesocontact.engines.lammps.TwoGrainSetup` for two grains, a
:class:`~mesocontact.engines.lammps.WallSetup` for a grain on a plane wall)
and an engine name into an object with ``advance(n)`` (the next ``n`` steps
as rows of overlap, normal approach speed, normal force and potential
energy) and ``close()``.  The rows of ``"lammps"`` and ``"reference"`` mean
the same thing step for step, so their results are comparable to round-off.
"""

from __future__ import annotations

import numpy as np

from .lammps import LammpsTwoGrain, LammpsWall, WallSetup

STEPPING_ENGINES = ("lammps", "reference")


def impact_runner(engine: str, setup, *, log: str | None = None, threads: int = 1):
    """A chunked runner of ``setup`` in ``engine`` (``"lammps"`` or ``"reference"``).

    Parameters
    ----------
    engine : {"lammps", "reference"}
    setup : TwoGrainSetup or WallSetup
    log : str, optional
        LAMMPS log file (``lammps`` only).
    threads : int
        OpenMP threads of the LAMMPS run (``lammps`` only).
    """
    wall = isinstance(setup, WallSetup)
    if engine == "lammps":
        return (LammpsWall if wall else LammpsTwoGrain)(setup, log=log, threads=threads)
    if engine == "reference":
        if wall:
            return _ReferenceWall(setup)
        from .reference import _ReferenceTwoGrain  # noqa: PLC0415

        return _ReferenceTwoGrain(setup)
    raise ValueError(f"engine ({engine!r}) must be one of {STEPPING_ENGINES} for a time-stepped "
                     "impact")


class _ReferenceWall:
    """The impact of a :class:`~mesocontact.engines.lammps.WallSetup` in the reference
    engine with a :class:`~mesocontact.engines.walls.PlaneWall` (the wall law of
    ``fix wall/gran/luding``), advanced in chunks like
    :class:`~mesocontact.engines.lammps.LammpsWall`: ``advance(n)`` returns n rows of
    (delta, vn, fn, pe), computed from the grain's state as LAMMPS's ``fix print`` does."""

    def __init__(self, setup: WallSetup):
        from .reference import ReferenceEngine  # noqa: PLC0415

        x0, v0 = setup.initial_state()
        self.engine = ReferenceEngine(
            x=np.array([[x0, 0.0, 0.0]]), v=np.array([[v0, 0.0, 0.0]]),
            radius=np.array([setup.radius]), mass=np.array([setup.mass]),
            params=setup.params, dt=setup.dt,
            walls=[setup.plane()])
        self.radius, self.wall_x = setup.radius, setup.wall_x

    def advance(self, nsteps: int):
        eng = self.engine
        rows = np.empty((nsteps, 4))
        # no eng.setup(): "run N pre no" skips LAMMPS's setup (run.cpp); step() sets up once
        for k in range(nsteps):
            eng.step()
            rows[k] = (self.radius - (eng.x[0, 0] - self.wall_x), -eng.v[0, 0], eng.f[0, 0],
                       eng.pe)
        return rows

    def close(self):
        pass
