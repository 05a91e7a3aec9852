"""Drive LAMMPS (``pair_style gran/luding``, ``fix wall/gran/luding``) from Python.

Everything here talks to a real LAMMPS instance; nothing re-implements the
law.  :func:`open_lammps` starts an instance with the plugin available (through
:mod:`mesocontact._lammps_hook`, for every supported LAMMPS);
:class:`LammpsTwoGrain` runs a head-on collision of two grains,
:class:`LammpsWall` one grain against a plane wall (docs/model.md sec. 11).
Both return the per-step overlap, normal speed, normal force and potential
energy, stepping with ``run N pre no post no`` so the caller can stop as soon
as the outcome is known. :func:`lammps_session` is :func:`open_lammps` for the
scenes that drive LAMMPS themselves (the many-grain scenes), closed on exit.
All of them pass LAMMPS's warnings (time step, deep overlaps) on as Python
warnings (:class:`LammpsWarning`, :func:`warn_lammps`, :class:`LogForwarder`):
the screen is off.  The impact drivers check the time step in Python first
(:func:`mesocontact.timestep.check_time_step`) and then leave out LAMMPS's
own time-step warning, so that a call warns once (docs/model.md sec. 14.4).
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from dataclasses import dataclass

import numpy as np

from .. import _lammps_hook
from .._warn import warn_caller
from ..params import Params
from ..timestep import Contact, check_time_step
from .threads import omp_cmdargs


def open_lammps(*, log: str | None = None, screen: bool = False, threads: int = 1):
    """A fresh in-process LAMMPS instance with ``gran/luding`` in it.

    Any supported LAMMPS Python module (a PyPI wheel from 2 Aug 2023 on, or
    LAMMPS's own module of a source build): the plugin this package carries is
    offered to it when it was built for that LAMMPS, else one the user put on
    ``LAMMPS_PLUGIN_PATH`` is used; if neither is there,
    :class:`mesocontact._lammps_hook.PluginMismatch` says which LAMMPS the
    plugin was built for (docs/install.md).  ``import lammps`` is deferred to
    here: importing mesocontact must not import it.  ``threads``: OpenMP
    threads (:func:`mesocontact.engines.threads.omp_cmdargs`)."""
    import lammps  # noqa: PLC0415

    _lammps_hook.prepare()
    args = ["-nocite", "-log", log or "none"] + omp_cmdargs(threads)
    if not screen:
        args += ["-screen", "none"]
    lmp = lammps.lammps(cmdargs=args)
    try:
        _lammps_hook.require_styles(lmp)
    except BaseException:
        lmp.close()
        raise
    return lmp


class LammpsWarning(RuntimeWarning):
    """A warning LAMMPS printed in a run that mesocontact drove (its screen is off)."""


_WARNING_LINE = re.compile(r"^WARNING: (.*?)(?: \([^()]*:\d+\))?\s*$")
#: the time-step warnings of the pair style and the wall fix (docs/model.md sec. 14.1)
_TIMESTEP_WARNING = re.compile(r"^(pair gran/luding|fix wall/gran/luding): timestep \S+ exceeds "
                               r"1/20 of the shortest")


def lammps_warnings(text: str) -> list[tuple[str, int]]:
    """The distinct ``WARNING:`` lines of a LAMMPS log, in order, with their counts.

    The source location LAMMPS appends (``(src/file.cpp:123)``) is dropped."""
    counts: dict[str, int] = {}
    for line in text.splitlines():
        m = _WARNING_LINE.match(line)
        if m:
            counts[m.group(1)] = counts.get(m.group(1), 0) + 1
    return list(counts.items())


def warn_lammps(text: str, *, timestep_warned: bool = False, expected=()) -> None:
    """Issue each distinct LAMMPS warning of ``text`` (log lines) once as a
    :class:`LammpsWarning`, attributed to the caller outside mesocontact.

    ``timestep_warned``: Python's guard (:func:`mesocontact.timestep.check_time_step`)
    has already warned about this run's time step, so LAMMPS's own time-step
    warning (the same rule, the same grains) is not repeated.  ``expected``:
    messages the driver causes on purpose (e.g. no time integration fix), not
    passed on."""
    for message, count in lammps_warnings(text):
        if (timestep_warned and _TIMESTEP_WARNING.match(message)) or message in expected:
            continue
        again = f" (printed {count} times)" if count > 1 else ""
        warn_caller(f"LAMMPS: {message}{again}", LammpsWarning)


class LogForwarder:
    """Hands on the warnings LAMMPS wrote to its log since the last call.

    ``forward()`` reads the log from where it stopped and issues each new
    distinct ``WARNING`` as a :class:`LammpsWarning` (:func:`warn_lammps`,
    whose ``timestep_warned`` and ``expected`` it passes on), for drivers
    that keep an instance open and run it many times.
    """

    def __init__(self, lmp, path: str, *, timestep_warned: bool = False, expected=()):
        self.lmp, self.path, self.timestep_warned = lmp, path, timestep_warned
        self.expected = tuple(expected)
        self._offset = 0

    def forward(self) -> None:
        if self.lmp is not None:
            self.lmp.flush_buffers()
        if not os.path.exists(self.path):
            return
        with open(self.path, errors="replace") as fh:
            fh.seek(self._offset)
            text = fh.read()
            self._offset = fh.tell()
        warn_lammps(text, timestep_warned=self.timestep_warned, expected=self.expected)


@contextlib.contextmanager
def lammps_session(*, log: str | None = None, timestep_warned: bool = False,
                   threads: int = 1):
    """:func:`open_lammps` as a context: closed on exit, its warnings forwarded.

    LAMMPS writes its log to ``log`` (or to a temporary file); on exit, also
    after an error, the instance is closed and every distinct ``WARNING`` line
    of the log becomes one Python warning (:class:`LammpsWarning`), since the
    caller never sees LAMMPS's screen.  ``timestep_warned``: see
    :func:`warn_lammps`; ``threads``: see :func:`open_lammps`.
    """
    with tempfile.TemporaryDirectory(prefix="mesocontact-") as tmp:
        path = log or os.path.join(tmp, "log.lammps")
        lmp = open_lammps(log=path, threads=threads)
        try:
            yield lmp
        finally:
            lmp.close()
            LogForwarder(None, path, timestep_warned=timestep_warned).forward()


def _start_gap(params: Params, v_inf: float, dt: float) -> float:
    """Surface gap at the start of an impact: one step of travel outside the
    interaction range ``|delta_a|`` (outside contact for jump-in adhesion,
    which pulls only once touched)."""
    reach = 0.0 if params.adhesion == "jumpin" else -params.delta_a
    return reach + v_inf * dt


@dataclass
class TwoGrainSetup:
    """Geometry and kinematics of a head-on collision along x."""

    params: Params
    radius1: float
    radius2: float
    mass1: float
    mass2: float
    v_inf: float          # relative approach speed outside the interaction range
    dt: float
    frozen2: bool = False  # grain 2 held fixed (fix freeze): a substrate
    units: str = "si"

    @property
    def reach(self) -> float:
        """Distance beyond contact over which the grains interact: |delta_a|."""
        return -self.params.delta_a

    def contacts(self) -> list[Contact]:
        """The one contact of the collision, for the time-step check: mr = m1 m2/(m1 + m2),
        or m1 against a frozen grain 2 (docs/model.md sec. 14.1)."""
        if self.frozen2:
            return [Contact(self.params, self.mass1, "a grain on a frozen grain")]
        mr = self.mass1 * self.mass2 / (self.mass1 + self.mass2)
        return [Contact(self.params, mr, "two grains")]

    def initial_state(self):
        """Positions and velocities: the gap starts one step of travel outside
        the interaction range (outside contact for jump-in adhesion, which
        pulls only once touched), velocities are split so the centre of mass
        rests (grain 2 rests if frozen)."""
        gap = _start_gap(self.params, self.v_inf, self.dt)
        x1 = -(self.radius1 + 0.5 * gap)
        x2 = self.radius2 + 0.5 * gap
        if self.frozen2:
            v1, v2 = self.v_inf, 0.0
        else:
            mtot = self.mass1 + self.mass2
            v1 = self.v_inf * self.mass2 / mtot
            v2 = -self.v_inf * self.mass1 / mtot
        return (x1, x2), (v1, v2)


@dataclass
class WallSetup:
    """Geometry and kinematics of a head-on impact of one grain on a plane wall.

    The wall is the plane ``x = wall_x`` (``fix wall/gran/luding ... xplane
    wall_x NULL``); the grain starts on its ``+x`` side and moves towards it
    at ``v_inf``.  The contact has ``mr = mass`` and ``a12 = 2 radius``
    (docs/model.md sec. 11).
    """

    params: Params
    radius: float
    mass: float
    v_inf: float          # approach speed outside the interaction range
    dt: float
    units: str = "si"
    wall_x: float = 0.0

    @property
    def reach(self) -> float:
        """Distance beyond contact over which grain and wall interact: |delta_a|."""
        return -self.params.delta_a

    def contacts(self) -> list[Contact]:
        """The grain-wall contact, for the time-step check: mr = m (docs/model.md sec. 11)."""
        return [Contact(self.params, self.mass, "a grain on a plane wall")]

    def initial_state(self):
        """Position and velocity (x components) of the grain: the gap starts
        one step of travel outside the interaction range, as for two grains."""
        gap = _start_gap(self.params, self.v_inf, self.dt)
        return self.wall_x + self.radius + gap, -self.v_inf

    def plane(self):
        """The wall as a :class:`~mesocontact.engines.walls.PlaneWall` (``lo`` side of
        ``x = wall_x``): LAMMPS's fix commands and the reference engine's wall both
        come from it."""
        from .walls import PlaneWall  # noqa: PLC0415

        return PlaneWall(self.params, axis=0, position=self.wall_x, side="lo")


def _lammps_input(setup: TwoGrainSetup) -> str:
    (x1, x2), _ = setup.initial_state()
    a1, a2 = setup.radius1, setup.radius2
    big = max(a1, a2)
    half = 4.0 * (a1 + a2) + 2.0 * setup.reach
    skin = 0.1 * min(a1, a2) + setup.reach
    lines = [
        f"units {setup.units}",
        "atom_style sphere",
        "atom_modify map array",
        "dimension 3",
        "boundary m m m",
        "comm_modify vel yes",
        f"region box block {-half!r} {half!r} {-2 * big!r} {2 * big!r} {-2 * big!r} {2 * big!r}",
        "create_box 2 box",
        f"create_atoms 1 single {x1!r} 0 0 units box",
        f"create_atoms 2 single {x2!r} 0 0 units box",
        f"set atom 1 diameter {2 * a1!r}",
        f"set atom 2 diameter {2 * a2!r}",
        f"set atom 1 mass {setup.mass1!r}",
        f"set atom 2 mass {setup.mass2!r}",
        f"neighbor {skin!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        "pair_style gran/luding",
        f"pair_coeff * * {setup.params.pair_coeff()}",
        f"timestep {setup.dt!r}",
        "fix integrate all nve/sphere",
    ]
    if setup.frozen2:
        lines += ["group substrate id 2", "fix hold substrate freeze"]
    return "\n".join(lines)


def _record_commands(setup: TwoGrainSetup, path: str) -> list[str]:
    """One line per step (step delta vn fn pe) from LAMMPS's end-of-step state.

    fix print is used because, unlike fix vector, it keeps working across
    ``run N pre no`` chunks (fix vector sizes its storage in init())."""
    a = setup.radius1 + setup.radius2
    dist = "sqrt((x[1]-x[2])^2+(y[1]-y[2])^2+(z[1]-z[2])^2)"
    return [
        f"variable mc_r equal {dist}",
        f"variable mc_delta equal {a!r}-v_mc_r",
        "variable mc_vn equal -((vx[1]-vx[2])*(x[1]-x[2])+(vy[1]-vy[2])*(y[1]-y[2])"
        "+(vz[1]-vz[2])*(z[1]-z[2]))/v_mc_r",
        "variable mc_fn equal (fx[1]*(x[1]-x[2])+fy[1]*(y[1]-y[2])+fz[1]*(z[1]-z[2]))/v_mc_r",
        'fix mc_rec all print 1 "$(step) $(v_mc_delta:%.17g) $(v_mc_vn:%.17g) '
        f'$(v_mc_fn:%.17g) $(pe:%.17g)" file {path} screen no',
    ]


class _ChunkedRun:
    """A LAMMPS instance advanced in chunks of ``run n pre no post no``.

    Subclasses give the input (:meth:`_commands`), which must end with a
    ``fix print`` of ``step`` and four more columns into ``path``.
    ``advance(n)`` returns the new rows, one per step.  With ``pre no`` LAMMPS
    skips the setup (no force re-evaluation between chunks, see src/run.cpp),
    so the chunks join into exactly one long run; only the first ``run 0`` has
    a setup.  The time step is checked first
    (:func:`mesocontact.timestep.check_time_step`: an error if unstable, a
    warning above the advised step); then each distinct ``WARNING`` LAMMPS
    writes to its log during a chunk is raised as a :class:`LammpsWarning`
    (a RuntimeWarning; the screen is off), except its time-step warning when
    Python has already warned.
    """

    def __init__(self, setup, *, log: str | None = None, threads: int = 1):
        self.setup = setup
        warned = check_time_step(setup.dt, setup.contacts(), where=type(self).__name__)
        self._dir = tempfile.TemporaryDirectory(prefix="mesocontact-")
        self._path = os.path.join(self._dir.name, "series.txt")
        self._log = log or os.path.join(self._dir.name, "log.lammps")
        self.lmp = open_lammps(log=self._log, threads=threads)
        self._warnings = LogForwarder(self.lmp, self._log, timestep_warned=warned)
        try:
            self.lmp.commands_list(self._commands(self._path))
            self.lmp.command("run 0 post no")  # builds lists and history once, prints step 0
        finally:
            self._warnings.forward()
        self._offset = 0
        self._last_step = -1
        self._read_new()

    def _commands(self, path: str) -> list[str]:
        raise NotImplementedError

    def _read_new(self) -> np.ndarray:
        with open(self._path) as fh:
            fh.seek(self._offset)
            text = fh.read()
            self._offset = fh.tell()
        rows = [line.split() for line in text.splitlines() if line and not line.startswith("#")]
        data = np.array(rows, dtype=float).reshape(-1, 5)
        data = data[data[:, 0] > self._last_step]
        if data.size:
            self._last_step = data[-1, 0]
        return data[:, 1:]

    def advance(self, nsteps: int) -> np.ndarray:
        try:
            self.lmp.command(f"run {int(nsteps)} pre no post no")
        finally:
            self._warnings.forward()
        rows = self._read_new()
        if rows.shape[0] != nsteps:
            raise RuntimeError(f"expected {nsteps} recorded steps from LAMMPS, got {rows.shape[0]}")
        return rows

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
            self._dir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class LammpsTwoGrain(_ChunkedRun):
    """A two-grain collision (:class:`TwoGrainSetup`) inside a live LAMMPS instance.

    ``advance(n)`` issues ``run n pre no post no`` and returns the new rows of
    (delta, vn, fn, pe), one per step (see :class:`_ChunkedRun`).
    """

    def _commands(self, path: str) -> list[str]:
        _, (v1, v2) = self.setup.initial_state()
        return (_lammps_input(self.setup).splitlines()
                + [f"set atom 1 vx {v1!r}", f"set atom 2 vx {v2!r}"]
                + _record_commands(self.setup, path))


def _wall_commands(setup: WallSetup, path: str) -> list[str]:
    """One grain and ``fix wall/gran/luding ... xplane wall_x NULL``; no pair style
    (one grain has no pairs, and the fix needs no neighbour list), the wall's
    energy in ``pe`` (``fix_modify energy yes``).  Without a pair cutoff LAMMPS
    would warn that it cannot sort atoms and that the ghost cutoff is 0 (both
    harmless for one grain): ``atom_modify sort 0`` and ``comm_modify cutoff``
    say so explicitly.

    Recorded each step: ``delta = a - (x - wall_x)``, ``vn = -vx`` (the wall is
    at rest), ``fn = fx`` (the force on the grain along the wall normal +x) and
    ``pe`` (the wall contact's recoverable energy, docs/model.md sec. 7)."""
    x0, v0 = setup.initial_state()
    a, xw = setup.radius, setup.wall_x
    half = 4.0 * a + setup.reach
    return [
        f"units {setup.units}",
        "atom_style sphere",
        "atom_modify map array sort 0 0.0",
        "dimension 3",
        "boundary m m m",
        f"comm_modify cutoff {2 * a + setup.reach!r}",
        f"region box block {xw - a!r} {xw + 2 * half!r} {-2 * a!r} {2 * a!r} {-2 * a!r} {2 * a!r}",
        "create_box 1 box",
        f"create_atoms 1 single {x0!r} 0 0 units box",
        f"set atom 1 diameter {2 * a!r}",
        f"set atom 1 mass {setup.mass!r}",
        f"set atom 1 vx {v0!r}",
        f"timestep {setup.dt!r}",
        "fix integrate all nve/sphere",
        *setup.plane().lammps_commands("wall"),
        f"variable mc_delta equal {a!r}-(x[1]-({xw!r}))",
        "variable mc_vn equal -vx[1]",
        "variable mc_fn equal fx[1]",
        'fix mc_rec all print 1 "$(step) $(v_mc_delta:%.17g) $(v_mc_vn:%.17g) '
        f'$(v_mc_fn:%.17g) $(pe:%.17g)" file {path} screen no',
    ]


class LammpsWall(_ChunkedRun):
    """One grain hitting a plane wall (:class:`WallSetup`) inside a live LAMMPS instance,
    through ``fix wall/gran/luding``; ``advance(n)`` returns rows of (delta, vn, fn, pe)."""

    def _commands(self, path: str) -> list[str]:
        return _wall_commands(self.setup, path)
