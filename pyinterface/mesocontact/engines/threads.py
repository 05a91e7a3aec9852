"""How many OpenMP threads a LAMMPS run of mesocontact uses.

LAMMPS runs ``pair_style gran/luding`` and ``fix wall/gran/luding`` on
threads through their ``/omp`` styles (``-sf omp -pk omp N``, LAMMPS's own
OPENMP switches; docs/pair_gran_luding.md, "Threads").  A threaded run sums
each grain's contact forces in another order than a serial one: the numbers
agree to round-off step by step, the same thread count gives the same
numbers every time, and in a many-grain flow the round-off grows like any
perturbation, so beds poured with different thread counts differ grain by
grain while their statistics agree.

Defaults (docs/pair_gran_luding.md, "Threads"): a many-grain scene (pack,
compact, die, drum) takes one thread per :data:`GRAINS_PER_THREAD` grains, up to
the cores available to the process: every step starts and joins the threads
of each /omp style (pair, walls, integrator), which a few hundred grains do
not repay (measured on 2 idle cores: pours of 400 to 1,600 grains took 0.82
to 1.21 of their 1-thread time on 2 threads, the 32,000-grain chute 0.53).
Several small beds use the cores side by side instead, one process each
(mesocontact.engines.processes, ``mesocontact pack --jobs``).
The two-grain impacts, the ASE calculator and ``crosscheck`` use one thread
(:data:`SERIAL`): an impact has one contact, nothing to share; a calculator
mostly holds a few grains; and ``crosscheck`` compares LAMMPS step by step
with the reference engine, which sums the forces in the serial loop's order
(bit for bit over the first steps of a free run).
"""

from __future__ import annotations

import numbers
import os

#: the thread count of runs whose results depend on the serial summation order
SERIAL = 1

#: grains per thread of a scene's default (BENCHMARKS.md, "Threads"): on 2
#: idle cores pours of 400-1,600 grains took 0.82-1.21 of their 1-thread
#: time on 2 threads, by the moment, the 32,000-grain chute 0.53: no clean
#: break-even below, so the default stays on the side measured to gain
GRAINS_PER_THREAD = 10000


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def thread_count(threads, where: str = "threads", grains: int | None = None) -> int:
    """``threads`` checked: an integer >= 1; None for the default, one thread
    per :data:`GRAINS_PER_THREAD` of ``grains`` up to :func:`available_cores`
    (all of them if ``grains`` is not given).

    A ValueError names ``where`` (the option or parameter) and the value."""
    if threads is None:
        cores = available_cores()
        return cores if grains is None else max(1, min(cores, int(grains) // GRAINS_PER_THREAD))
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
