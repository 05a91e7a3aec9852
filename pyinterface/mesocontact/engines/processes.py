"""Independent LAMMPS runs side by side, each in a process of its own.

A sweep of small beds (a few hundred grains each) gains nothing from threads
(docs/pair_gran_luding.md, "Threads") but every core can pour a bed of its
own.  :func:`in_processes` runs the calls in fresh Python processes
(``spawn``: a clean LAMMPS and MPI in each, never a copy of the caller's) and
passes each call's warnings on to the caller, labelled, so that nothing
LAMMPS warns about is lost on the way.

``spawn`` imports the caller's ``__main__`` in every process: a script that
uses more than one process needs the ``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import warnings

from .threads import available_cores

__all__ = ["in_processes", "process_count"]


def process_count(jobs, calls: int, threads_per_call: int = 1, where: str = "jobs") -> int:
    """``jobs`` checked: an integer >= 1, or None for as many as the cores
    available hold calls of ``threads_per_call`` threads; never more than
    ``calls``.  A ValueError names ``where`` and the value."""
    if jobs is None:
        jobs = max(1, available_cores() // max(1, threads_per_call))
    elif isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"{where} ({jobs!r}) must be an integer >= 1 (runs at once) or None "
                         "(as many as the cores hold)")
    return max(1, min(jobs, calls))


def in_processes(function, calls, jobs: int, label=None):
    """Yield ``(k, function(*calls[k]))`` for every k, as the calls finish.

    ``jobs`` 1 runs them here, one after the other, in order.  Otherwise up
    to ``jobs`` at once in worker processes (``function`` and its arguments
    must pickle); each warning a call raised is raised again here, its
    message prefixed by ``label(k)``.  An exception in a call, or the caller
    leaving the loop, cancels the calls not yet started and is raised."""
    calls = list(calls)
    if jobs <= 1:
        for k, args in enumerate(calls):
            yield k, function(*args)
        return
    context = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=context)
    try:
        futures = {pool.submit(_call_keeping_warnings, function, args): k
                   for k, args in enumerate(calls)}
        for future in concurrent.futures.as_completed(futures):
            k = futures[future]
            result, caught = future.result()
            prefix = f"{label(k)}: " if label else ""
            for category, message in caught:
                warnings.warn(f"{prefix}{message}", category, stacklevel=3)
            yield k, result
    except BaseException:
        # the calls already running finish in their processes; none starts
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _call_keeping_warnings(function, args):
    """In a worker: the call's result and its warnings (category, message)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = function(*args)
    return result, [(w.category, str(w.message)) for w in caught]
