"""The loop the benchmark harnesses share: timed runs of several variants,
alternated run by run so that drifts in machine load hit all of them, and
their medians as ratios against a baseline measured in the same session."""

from __future__ import annotations

import statistics


def alternate(names, repeats, run):
    """Call ``run(name) -> (seconds, info)`` for every name, ``repeats`` rounds.

    Returns ``({name: [seconds, ...]}, {name: info of its last run})``.
    """
    times = {name: [] for name in names}
    info = {}
    for _ in range(repeats):
        for name in names:
            seconds, info[name] = run(name)
            times[name].append(seconds)
    return times, info


def medians(times, baseline):
    """``{name: (median seconds, ratio to the baseline's median)}``; ratios are
    nan when the baseline was not measured."""
    base = statistics.median(times[baseline]) if baseline in times else None
    out = {}
    for name, runs in times.items():
        med = statistics.median(runs)
        out[name] = (med, med / base if base else float("nan"))
    return out


def omp_args(threads):
    """LAMMPS command-line switches for a run on ``threads`` OpenMP threads
    (``-sf omp -pk omp N``: every style with an /omp version uses it), or
    none for the plain serial styles (``threads`` None or 0)."""
    return ["-sf", "omp", "-pk", "omp", str(threads)] if threads else []


def threaded_names(names, threads):
    """The variants of a threaded comparison: ``"name @T"`` for each thread
    count (the names themselves when ``threads`` is empty)."""
    if not threads:
        return list(names)
    return [f"{name} @{t}" for name in names for t in threads]


def split_threads(variant):
    """``"name @T"`` -> (name, T); a plain name -> (name, None)."""
    name, _, t = variant.rpartition(" @")
    return (name, int(t)) if name else (variant, None)


def thread_speedups(times, threads):
    """{variant: median time at 1 thread / median time at T} for each
    ``"name @T"`` variant with a ``"name @1"`` measured alongside."""
    import statistics  # noqa: PLC0415

    out = {}
    for variant, runs in times.items():
        name, t = split_threads(variant)
        one = f"{name} @1"
        if t is not None and one in times:
            out[variant] = statistics.median(times[one]) / statistics.median(runs)
    return out
