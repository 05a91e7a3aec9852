"""The time-step guard of every Python entry point (docs/model.md sec. 14.4).

One rule for the whole package: the twin of the LAMMPS time-step check
(sec. 14.1) and the stability limit of velocity Verlet (sec. 14.3), both per
contact from :class:`~mesocontact.params.Params` (:meth:`~Params.shortest_time`,
:meth:`~Params.stable_dt`):

- ``dt > shortest_time / 20`` (the advised step): a :class:`TimestepWarning`
  (a ``RuntimeWarning``, shown by default) naming dt, the advised limit, the
  recommended step (``shortest_time / 50``) and the stability limit;
- ``dt >= stable_dt``: a ``ValueError`` naming the stability limit, the
  stiffest branch and the recommended step. Such a run blows up.

A run is described by the contacts it can make (:class:`Contact`: the
coefficients, the reduced mass and a name); :func:`grain_contacts` lists
them for grains of given types and masses exactly as the pair style does
(lightest mobile grain of each type; two grains of one type only if the type
has two; ``mr = m_i`` against a frozen grain or a wall).
:func:`check_time_step` applies the rule.  Inside :func:`warn_once` (every
entry point that checks more than once per call opens it) each warning is
given once; the LAMMPS drivers drop LAMMPS's own time-step warning for a run
the guard has warned about (:func:`mesocontact.engines.lammps.warn_lammps`),
so the user reads one warning per call, the guard's.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from typing import NamedTuple

import numpy as np

from ._warn import warn_caller
from .params import ADVISED_DT_FRACTION, RECOMMENDED_DT_FRACTION, Params

__all__ = ["Contact", "TimeStepLimits", "TimestepWarning", "check_time_step",
           "grain_contacts", "time_step_limits", "warn_once"]


class TimestepWarning(RuntimeWarning):
    """The time step exceeds the advised one (1/20 of the shortest contact time)."""


class Contact(NamedTuple):
    """One kind of contact a run can make."""

    params: Params
    mr: float        # reduced mass, mass (m_i against a frozen grain or a wall)
    what: str        # e.g. "type pair (1, 2)", "walls[0]", "two grains"


class TimeStepLimits(NamedTuple):
    """The time-step limits of a set of contacts (the shortest over all of them)."""

    shortest_time: float   # min of Params.shortest_time(mr), time
    shortest: str          # the contact and time scale that set it
    advised_dt: float      # shortest_time / 20: above it, a warning
    recommended_dt: float  # shortest_time / 50
    stable_dt: float       # min of Params.stable_dt(mr): at or above it, an error
    stiffest: str          # the contact and branch that set it


def time_step_limits(contacts) -> TimeStepLimits | None:
    """The limits of ``contacts`` (an iterable of :class:`Contact`), None if empty."""
    contacts = list(contacts)
    if not contacts:
        return None
    t_min, short = math.inf, ""
    t_stab, stiff = math.inf, ""
    for c in contacts:
        for what, t in c.params.time_scales(c.mr).items():
            if t < t_min:
                t_min, short = t, f"{c.what}, mr = {c.mr:.6g}: {what}"
        for what, t in c.params.stability_limits(c.mr).items():
            if t < t_stab:
                t_stab, stiff = t, f"{c.what}, mr = {c.mr:.6g}: {what}"
    return TimeStepLimits(t_min, short, ADVISED_DT_FRACTION * t_min,
                          RECOMMENDED_DT_FRACTION * t_min, t_stab, stiff)


_WARNED = contextvars.ContextVar("mesocontact_timestep_warned", default=None)


@contextlib.contextmanager
def warn_once():
    """Within this block :func:`check_time_step` gives each warning once.

    For entry points that check several times in one call (a sweep of
    impacts, the command line, a crosscheck that runs LAMMPS and the
    reference engine): a warning is repeated only if its numbers (dt, the
    shortest contact time, the stability limit, as printed) differ; the entry
    point and the contact it names do not count.
    Nested blocks share the outermost one."""
    if _WARNED.get() is not None:
        yield
        return
    token = _WARNED.set(set())
    try:
        yield
    finally:
        _WARNED.reset(token)


def check_time_step(dt, contacts, *, where: str) -> bool:
    """Refuse an unstable ``dt``, warn about one above the advised step.

    Parameters
    ----------
    dt : float
        The time step, time.
    contacts : iterable of Contact
        Every kind of contact the run can make (nothing is checked if empty).
    where : str
        The entry point, named at the start of the messages.

    Returns
    -------
    bool
        True if dt exceeds the advised step (the warning was issued, or had
        been already inside :func:`warn_once`).

    Raises
    ------
    ValueError
        If dt is not a finite number > 0, or ``dt >= stable_dt``: the message
        states the stability limit, the stiffest branch and the recommended dt.
    """
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"{where}: dt ({dt!r}) must be a finite time step > 0")
    dt = float(dt)
    lim = time_step_limits(contacts)
    if lim is None or not dt > lim.advised_dt:
        return False
    if dt >= lim.stable_dt:
        raise ValueError(
            f"{where}: dt = {dt:.6g} is at or beyond the stability limit {lim.stable_dt:.6g} "
            f"of velocity Verlet for the stiffest branch ({lim.stiffest}); the run would "
            f"blow up (docs/model.md sec. 14.3). Use dt <= {lim.recommended_dt:.6g} "
            f"(recommended, 1/50 of the shortest contact time {lim.shortest_time:.6g})")
    text = (f"dt = {dt:.6g} exceeds 1/20 of the shortest contact time "
            f"{lim.shortest_time:.6g} ({lim.shortest}), i.e. the advised dt <= "
            f"{lim.advised_dt:.6g}; recommended dt <= {lim.recommended_dt:.6g} (velocity "
            f"Verlet is unstable from dt = {lim.stable_dt:.6g})")
    seen = _WARNED.get()
    key = f"{dt:.6g} {lim.shortest_time:.6g} {lim.stable_dt:.6g}"   # as printed
    if seen is None or key not in seen:
        warn_caller(f"{where}: {text}", TimestepWarning)
        if seen is not None:
            seen.add(key)
    return True


def grain_contacts(pair_params, types, mass, frozen=None, walls=()) -> list[Contact]:
    """The contacts grains can make, with the lightest grains, as LAMMPS checks them.

    For each type pair ``(I, J)`` (``I <= J``): ``mr = m_I m_J / (m_I + m_J)``
    of the lightest mobile grain of each type if both have mobile grains (for
    ``I == J`` only if the type has two), and ``mr = m_I`` against a type
    that has frozen grains.  Each wall: ``mr`` = the lightest mobile grain
    (docs/model.md secs. 11, 14.1).

    Parameters
    ----------
    pair_params : dict
        ``{(ti, tj): Params}`` for every pair ``ti <= tj`` of the types present
        (mixed where not set).
    types, mass : array_like (N,)
        Type and mass of every grain (frozen ones may have any mass).
    frozen : array_like of bool (N,), optional
        Grains held fixed (``fix freeze``).
    walls : sequence of Params
        The coefficients of each wall (``fix wall/gran/luding``).
    """
    types = np.asarray(types)
    mass = np.asarray(mass, dtype=float)
    frozen = np.zeros(len(types), bool) if frozen is None else np.asarray(frozen, bool)
    mobile = ~frozen
    light, count, held = {}, {}, {}
    for t in np.unique(types):
        sel = types == t
        ms = mass[sel & mobile]
        light[int(t)] = float(ms.min()) if ms.size else None
        count[int(t)] = int(ms.size)
        held[int(t)] = bool(np.any(sel & frozen))
    out = []
    for (ti, tj), p in sorted(pair_params.items()):
        mi, mj = light.get(ti), light.get(tj)
        if mi is not None and mj is not None and (ti != tj or count[ti] > 1):
            out.append(Contact(p, mi * mj / (mi + mj), f"type pair ({ti}, {tj})"))
        if mi is not None and held.get(tj):
            out.append(Contact(p, mi, f"type {ti} on frozen type {tj}"))
        if ti != tj and mj is not None and held.get(ti):
            out.append(Contact(p, mj, f"type {tj} on frozen type {ti}"))
    lightest = min((m for m in light.values() if m is not None), default=None)
    if lightest is not None:
        out += [Contact(w, lightest, f"walls[{k}]") for k, w in enumerate(walls)]
    return out
