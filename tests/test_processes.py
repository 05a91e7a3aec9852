"""Beds side by side in processes of their own (mesocontact.engines.processes,
pack_sweep(jobs=), mesocontact pack --jobs)."""

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from mesocontact.engines.processes import in_processes, process_count
from mesocontact.engines.threads import available_cores
from mesocontact.scenes.packings.packing_sweep import pack_sweep

from conftest import child_env


class BedWarning(RuntimeWarning):
    pass


def _square_and_warn(x):
    # module level: the worker processes import this test file to find it
    if x % 2:
        warnings.warn(f"odd {x}", BedWarning)
    return x * x, os.getpid()


def _fail_on_three(x):
    if x == 3:
        raise ValueError("bed 3 failed")
    return x


def test_every_call_in_its_slot_in_other_processes_and_its_warnings_passed_on_labelled():
    """Five calls on 2 processes: each result comes back under its own index,
    computed in a process other than this one, and every warning a call
    raised is raised here once, with its category and the call's label."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = dict(in_processes(_square_and_warn, [(x,) for x in range(5)], 2,
                                label=lambda k: f"call {k}"))
    assert sorted(got) == list(range(5))
    assert [got[k][0] for k in range(5)] == [0, 1, 4, 9, 16]
    assert all(pid != os.getpid() for _, pid in got.values())
    mine = sorted(str(w.message) for w in caught if w.category is BedWarning)
    assert mine == ["call 1: odd 1", "call 3: odd 3"]


def test_one_job_runs_in_this_process_in_order():
    with pytest.warns(BedWarning, match=r"^odd 1$"):
        got = list(in_processes(_square_and_warn, [(x,) for x in range(3)], 1))
    assert [k for k, _ in got] == [0, 1, 2]
    assert all(pid == os.getpid() for _, (_, pid) in got)


def test_a_failed_call_is_raised_here():
    with pytest.raises(ValueError, match="bed 3 failed"):
        list(in_processes(_fail_on_three, [(x,) for x in range(6)], 2))


def test_process_count_checks_and_caps():
    assert process_count(None, 100, 1) == available_cores()
    assert process_count(None, 1, 1) == 1
    assert process_count(None, 100, 10 * available_cores()) == 1
    assert process_count(8, 3) == 3
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match=r"jobs \(.*\) must be an integer >= 1"):
            process_count(bad, 4)
    with pytest.raises(ValueError, match=r"--jobs \(0\)"):
        process_count(0, 4, where="--jobs")


def test_sweep_on_two_processes_pours_the_beds_of_one():
    """Two settled beds (Bo 0 and 3, 160 grains) poured at once on 2 processes
    equal, bit for bit, the same beds poured one after the other: each is one
    LAMMPS run either way, and the results land in their grid places."""
    kw = dict(n=160, floor_cells=4)
    one = pack_sweep([0.0, 3.0], jobs=1, **kw)
    two = pack_sweep([0.0, 3.0], jobs=2, **kw)
    assert one.settled.all() and one.n_slab.min() > 50
    assert np.array_equal(one.packing_fraction, two.packing_fraction)
    assert np.array_equal(one.coordination, two.coordination)
    assert [r["bond"] for r in two.runs] == [0.0, 3.0]
    assert one.packing_fraction[0, 0, 0] != one.packing_fraction[0, 1, 0]


def test_cli_pours_the_same_beds_with_two_jobs_and_says_so():
    """``mesocontact pack`` with two beds and ``--jobs 2`` (a process of its
    own; ``python -m mesocontact`` has the main guard that spawn needs) says
    it pours 2 at once and reports the same beds, to the last digit of its
    JSON, as ``--jobs 1``."""
    argv = [sys.executable, "-m", "mesocontact", "pack", "--bond", "0", "3", "--n", "160",
            "--floor", "4", "--json"]
    out = {}
    for jobs in ("1", "2"):
        run = subprocess.run(argv + ["--jobs", jobs], capture_output=True, text=True,
                             timeout=600, env=child_env())
        assert run.returncode == 0, run.stdout + run.stderr
        out[jobs] = run.stdout
    assert "2 bed(s) at once, each in its own process" in out["2"]
    assert "one bed after the other" in out["1"]
    one, two = (json.loads(out[j].strip().splitlines()[-1]) for j in ("1", "2"))
    for key in ("packing_fraction", "coordination", "n_slab"):
        assert one[key] == two[key], key


def test_drum_sweep_on_two_processes_turns_the_drums_of_one():
    """Two drums of triangles (Bo 0 and 2, 150 grains, 0.2 turns) at once on 2
    processes: the torque on each drum and its contacts at every sample equal,
    bit for bit, the drums run one after the other, in the order of the Bond
    numbers."""
    from mesocontact.scenes.packings.drum import DrumConfig, drum_sweep

    cfg = DrumConfig(n=150, spin_up=0.15, measure=0.05)
    seen = []
    one = drum_sweep([0.0, 2.0], cfg, jobs=1)
    two = drum_sweep([0.0, 2.0], cfg, jobs=2, report=lambda k, r: seen.append(k))
    assert sorted(seen) == [0, 1]
    assert [r.config.bond for r in two] == [0.0, 2.0]
    for a, b in zip(one, two):
        assert np.count_nonzero(a.contacts) > 20
        assert np.array_equal(a.torque, b.torque) and np.array_equal(a.contacts, b.contacts)
    assert not np.array_equal(one[0].torque, one[1].torque)
