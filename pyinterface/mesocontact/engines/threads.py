"""How many OpenMP threads a LAMMPS run of mesocontact uses.

LAMMPS runs ``pair_style gran/luding`` and ``fix wall/gran/luding`` on
threads through their ``/omp`` styles (``-sf omp -pk omp N``, LAMMPS's own
OPENMP switches; docs/pair_gran_luding.md, "Threads").  A threaded run sums
each grain's contact forces in another order than a serial one: the numbers
agree to round-off step by step, the same thread count gives the same
numbers every time, and in a many-grain flow the round-off grows like any
perturbation, so beds poured with different thread counts differ grain by
grain while their statistics agree.

Defaults (docs/pair_gran_luding.md, "Threads"): the many-grain scenes (pack,
compact, die) use every core available to the process; the two-grain
impacts, the ASE calculator and ``crosscheck`` use one thread
(:data:`SERIAL`): an impact has one contact, nothing to share, and
``crosscheck`` compares LAMMPS step by step with the reference engine,
which sums the forces in the serial loop's order (bit for bit over the first
steps of a free run).
"""

from __future__ import annotations

import numbers
import os

#: the thread count of runs whose results depend on the serial summation order
SERIAL = 1


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def thread_count(threads, where: str = "threads") -> int:
    """``threads`` checked: an integer >= 1, or None for :func:`available_cores`.

    A ValueError names ``where`` (the option or parameter) and the value."""
    if threads is None:
        return available_cores()
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or threads < 1:
        raise ValueError(f"{where} ({threads!r}) must be an integer >= 1 (OpenMP threads per "
                         "LAMMPS process)")
    return int(threads)


def omp_cmdargs(threads: int) -> list[str]:
    """LAMMPS command-line switches for ``threads`` threads: none for 1 (the
    plain serial styles), else ``-sf omp -pk omp N`` (every style with an
    ``/omp`` version takes it: gran/luding/omp, wall/gran/luding/omp,
    nve/sphere/omp, ...)."""
    n = thread_count(threads)
    return [] if n == 1 else ["-sf", "omp", "-pk", "omp", str(n)]
