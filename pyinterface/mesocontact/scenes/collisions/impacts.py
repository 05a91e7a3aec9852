"""Head-on impacts (two grains, or a grain on a plane wall) with any of the three engines.

``impact(params, radius, density, velocity, engine=...)`` collides two grains
approaching at ``velocity`` (their relative speed outside the interaction
range, the paper's v_i^inf), or with ``wall=True`` one grain and a plane wall
of infinite mass (``fix wall/gran/luding`` in LAMMPS; docs/model.md sec. 11:
mr = m, a12 = 2a), and reports the coefficients of restitution of the
paper's eq. (16):

- ``e``   = separation speed at infinity / approach speed at infinity (16a),
  0 when the pair stays bound;
- ``e_n`` = v_f / v_i, the contact part, at zero overlap.

Engines: ``"lammps"`` (the pair style, through the ``lammps`` module),
``"reference"`` (the NumPy engine, which replicates LAMMPS step by step) and
``"exact"`` (the event-driven exact solution, no time step).  The two
time-stepping engines produce a per-step series that :func:`_outcome` reads
the same way, so their results are comparable to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...engines.lammps import TwoGrainSetup, WallSetup
from ...engines.runners import impact_runner
from ...engines.threads import SERIAL, thread_count
from ...params import Params, reduced_mass, reduced_radius, sphere_mass
from ...timestep import check_time_step, warn_once

ENGINES = ("lammps", "reference", "exact")
#: what the grain hits: ImpactResult.partner
PARTNERS = ("grain", "frozen grain", "wall")


@dataclass
class ImpactResult:
    """Outcome of one collision (SI or whatever consistent units were given)."""

    e: float                 # eq. 16a: v_f^inf / v_i^inf, 0 if bound
    e_n: float               # v_f / v_i at zero overlap (contact part)
    stuck: bool              # the pair never separated
    dmax: float              # largest overlap reached
    v_inf: float             # approach speed at infinity
    chi: float               # impact speed at first contact over v_p (eq. 13)
    engine: str
    dt: float | None
    steps: int = 0
    series: dict = field(default_factory=dict, repr=False)  # t, delta, vn, fn, pe (record=True)
    partner: str = "grain"   # what grain 1 hit: "grain", "frozen grain" or "wall" (PARTNERS)


def _noncontact_potential(params: Params, delta):
    """U(delta) of docs/model.md sec. 7 for delta_a < delta <= 0 (0 below delta_a)."""
    if params.adhesion == "none":
        return np.zeros_like(delta)
    da = params.delta_a
    u = -params.fa * (delta - da) - 0.5 * params.kca * (delta**2 - da**2)
    return np.where(delta > da, u, 0.0)


def _speed_at_contact(params: Params, mr: float, v_inf: float) -> float:
    """v_i from v_i^inf by energy conservation outside contact (eq. 17)."""
    if params.adhesion != "reversible":
        return v_inf
    return math.sqrt(v_inf**2 - 2.0 * float(_noncontact_potential(params, np.array(0.0))) / mr)


@dataclass
class _Outcome:
    decided: bool
    e: float = 0.0
    e_n: float = 0.0
    stuck: bool = False


def _outcome(params: Params, mr: float, v_inf: float, delta: np.ndarray, vn: np.ndarray,
             fn: np.ndarray | None = None) -> _Outcome:
    """Read a per-step series of overlap, approach speed (and normal force).

    Separated: after first contact the pair is outside the interaction range
    and moving apart; from then on no force acts, so -vn is v_f^inf.
    Bound: it turned back (moving apart, then approaching) while still inside
    the range; the law cannot return the energy to escape (docs/model.md sec. 7).
    Or it came to rest in contact at a force balance (speed below 1e-9 v_inf
    and force below 1e-9 of the largest): an over-critically damped pair
    creeps to its force-free overlap without ever turning, and stays.
    """
    reach = -params.delta_a
    touching = np.flatnonzero(delta > 0.0)
    if touching.size == 0:
        return _Outcome(False)
    k0 = touching[0]
    d, v = delta[k0:], vn[k0:]

    left = np.flatnonzero((d <= 0.0) & (v < 0.0))
    e_n = 0.0
    if left.size:
        k = left[0]
        v_f2 = v[k] ** 2 + 2.0 * float(_noncontact_potential(params, d[k])
                                       - _noncontact_potential(params, np.array(0.0))) / mr
        e_n = math.sqrt(max(v_f2, 0.0)) / _speed_at_contact(params, mr, v_inf)

    gone = np.flatnonzero((d <= -reach) & (v < 0.0))
    turned = np.flatnonzero((v[:-1] < 0.0) & (v[1:] >= 0.0) & (d[1:] > -reach)) + 1
    if fn is not None and turned.size == 0:
        f = np.abs(fn[k0:])
        rest = np.flatnonzero((d > 0.0) & (np.abs(v) <= 1e-9 * v_inf) & (f <= 1e-9 * f.max()))
        if rest.size and (gone.size == 0 or rest[0] < gone[0]):
            turned = rest[:1]
    if turned.size and (gone.size == 0 or turned[0] < gone[0]):
        return _Outcome(True, 0.0, e_n if left.size and left[0] < turned[0] else 0.0, True)
    if gone.size:
        return _Outcome(True, float(-v[gone[0]] / v_inf), e_n, False)
    return _Outcome(False)


def _time_series(engine: str, setup, mr: float, chunk: int, max_steps: int, log: str | None,
                 threads: int = SERIAL):
    runner = impact_runner(engine, setup, log=log, threads=threads)
    try:
        parts, steps = [], 0
        while True:
            parts.append(runner.advance(chunk))
            steps += chunk
            rows = np.concatenate(parts)
            out = _outcome(setup.params, mr, setup.v_inf, rows[:, 0], rows[:, 1], rows[:, 2])
            if out.decided:
                return out, rows, steps
            if steps >= max_steps:
                raise RuntimeError(
                    f"impact ({engine}): no outcome after {steps} steps of {setup.dt:g}; "
                    f"largest overlap {rows[:, 0].max():g}; raise t_max")
    finally:
        runner.close()


def impact_geometry(radius: float, density: float, radius2: float | None = None,
                    density2: float | None = None, *, frozen: bool = False,
                    wall: bool = False) -> tuple[float, float, float, float]:
    """Masses and contact geometry of a head-on impact: ``(m1, m2, mr, a12)``.

    Two grains: ``mr = m1 m2/(m1 + m2)`` (``m1`` if grain 2 is ``frozen``),
    ``a12 = 2 a1 a2/(a1 + a2)`` (docs/model.md sec. 1).  A plane wall
    (``wall=True``, sec. 11): ``m2 = inf``, ``mr = m1``, ``a12 = 2 a1``; a second
    grain (``radius2``, ``density2``, ``frozen``) is then an error.
    """
    if wall:
        given = [f"{k}={v!r}" for k, v in (("radius2", radius2), ("density2", density2),
                                           ("frozen", frozen or None)) if v is not None]
        if given:
            raise ValueError(
                "wall=True: the grain hits a plane wall, which has no radius, density or "
                f"freezing of its own; leave out {', '.join(given)}")
        m1 = sphere_mass(radius, density)
        return m1, math.inf, m1, reduced_radius(radius, math.inf)
    radius2 = radius if radius2 is None else float(radius2)
    density2 = density if density2 is None else float(density2)
    m1, m2 = sphere_mass(radius, density), sphere_mass(radius2, density2)
    return m1, m2, reduced_mass(m1, math.inf if frozen else m2), reduced_radius(radius, radius2)


def impact_setup(params: Params, radius: float, density: float, velocity: float, dt: float,
                 radius2: float | None = None, density2: float | None = None, *,
                 frozen: bool = False, wall: bool = False, units: str = "si"):
    """The start of a head-on impact for a time-stepping engine
    (:func:`mesocontact.engines.runners.impact_runner`): a
    :class:`~mesocontact.engines.lammps.WallSetup` with ``wall``, else a
    :class:`~mesocontact.engines.lammps.TwoGrainSetup`."""
    m1, m2, _, _ = impact_geometry(radius, density, radius2, density2, frozen=frozen, wall=wall)
    if wall:
        return WallSetup(params, radius, m1, velocity, dt, units=units)
    radius2 = radius if radius2 is None else float(radius2)
    return TwoGrainSetup(params, radius, radius2, m1, m2, velocity, dt, frozen2=frozen, units=units)


def impact(params: Params, radius: float, density: float, velocity: float, engine: str = "lammps",
           dt: float | None = None, radius2: float | None = None, density2: float | None = None,
           *, frozen: bool = False, wall: bool = False, record: bool = False,
           t_max: float | None = None, units: str = "si", log: str | None = None,
           threads: int = SERIAL) -> ImpactResult:
    """Collide two grains, or a grain and a plane wall, head-on and measure the restitution.

    Parameters
    ----------
    params : Params
        Contact parameters (the same for the pair, or for grain and wall).
    radius, density : float
        Grain 1 (m, kg/m^3 in SI). ``radius2``/``density2`` default to grain 1.
    velocity : float
        Relative approach speed before the grains interact (m/s), v_i^inf.
    engine : {"lammps", "reference", "exact"}
    dt : float, optional
        Time step; default ``params.recommended_dt(mr)`` (1/50 of the shortest
        contact time).  Above 1/20 of that time a
        :class:`~mesocontact.timestep.TimestepWarning`; at or beyond the
        stability limit of velocity Verlet (``params.stable_dt(mr)``) a
        ValueError (docs/model.md sec. 14.4).
    frozen : bool
        Hold grain 2 fixed (``fix freeze``), e.g. a large substrate grain;
        then mr = m_1.
    wall : bool
        Grain 1 hits a plane wall of infinite mass instead of a second grain
        (docs/model.md sec. 11): mr = m_1, a12 = 2 radius, chi = v_i /
        ``params.v_p(m_1, 2 radius)``. In LAMMPS the wall is ``fix
        wall/gran/luding ... xplane``; ``radius2``, ``density2`` and
        ``frozen`` must not be given. ``result.partner`` is ``"wall"``.
    record : bool
        Keep the per-step series (t, delta, vn, fn, pe) in ``result.series``.
    t_max : float, optional
        Give up (RuntimeError) after this much simulated time; default
        2000 contact times of the k1 branch.
    units : str
        LAMMPS unit style for the ``lammps`` engine (numbers are passed as given).
    log : str, optional
        LAMMPS log file (``lammps`` engine); LAMMPS warnings are raised as
        Python warnings either way.
    threads : int
        OpenMP threads of the ``lammps`` engine (default 1: one contact has
        nothing to share; :mod:`mesocontact.engines.threads`).
    """
    # plain floats: numpy scalars would print as np.float64(...) in LAMMPS input
    radius, density, velocity = float(radius), float(density), float(velocity)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    threads = thread_count(threads)
    if not (velocity > 0.0 and math.isfinite(velocity)):
        raise ValueError(f"velocity must be a finite speed > 0, got {velocity!r}")
    _, _, mr, a12 = impact_geometry(radius, density, radius2, density2, frozen=frozen, wall=wall)
    partner = "wall" if wall else "frozen grain" if frozen else "grain"
    v_i = _speed_at_contact(params, mr, velocity)
    chi = v_i / params.v_p(mr, a12) if not params.elastic else 0.0

    if engine == "exact":
        from ...engines.exact import collide  # noqa: PLC0415

        c = collide(params, a12, mr, velocity, t_max=t_max, record=record)
        series = {}
        if record:
            t = np.linspace(0.0, min(1.2 * c.t_last, c.t_end), 2001)  # t_end is inf once free
            series = dict(zip(("delta", "vn", "fn"), c.sample(t)), t=t)
        return ImpactResult(c.e, c.e_n, bool(c.stuck), c.dmax, velocity, chi, engine, None,
                            series=series, partner=partner)

    dt = params.recommended_dt(mr) if dt is None else float(dt)
    if not (dt > 0.0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a finite time step > 0, got {dt!r}")
    setup = impact_setup(params, radius, density, velocity, dt, radius2, density2, frozen=frozen,
                         wall=wall, units=units)
    t_c = math.pi * math.sqrt(mr / params.k1)  # undamped: the damped t_c diverges at critical damping
    t_max = 2000.0 * t_c if t_max is None else t_max
    chunk = max(64, int(math.ceil(t_c / dt)))
    with warn_once():   # the engine checks again: one warning per call
        check_time_step(dt, setup.contacts(), where="impact")
        out, rows, steps = _time_series(engine, setup, mr, chunk, int(t_max / dt) + chunk, log,
                                        threads)

    series = {}
    if record:
        series = dict(t=dt * np.arange(1, rows.shape[0] + 1), delta=rows[:, 0], vn=rows[:, 1],
                      fn=rows[:, 2], pe=rows[:, 3])
    return ImpactResult(out.e, out.e_n, out.stuck, float(rows[:, 0].max()), velocity, chi,
                        engine, dt, steps, series, partner)
