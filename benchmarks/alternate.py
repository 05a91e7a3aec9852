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
