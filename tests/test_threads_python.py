"""Threads from Python: the scenes, the command line, ``mesocontact.impact`` and
the ASE calculator pass their thread count on to LAMMPS (``-sf omp -pk omp
N``: gran/luding/omp, wall/gran/luding/omp), and what they measure keeps its
independent check: the crosscheck against the reference engine, the serial
run of the same input.
"""

import os
import re

import numpy as np
import pytest
from ase import Atoms

import mesocontact as mc
from mesocontact.ase import LudingCalculator
from mesocontact.engines.threads import (GRAINS_PER_THREAD, available_cores, omp_cmdargs,
                                         thread_count)
from mesocontact.params import sphere_mass
from mesocontact.scenes.crosschecks.crosscheck import crosscheck
from mesocontact.scenes.crosschecks.crosscheck_mesh import mesh_crosscheck
from mesocontact.scenes.packings import packing
from mesocontact.scenes.packings.drum import DrumConfig, drum

A, RHO = 1.1e-3, 2000.0


def _omp_threads_in_log(path):
    """The thread count gran/luding/omp reported in a LAMMPS log (None: not used)."""
    m = re.search(r"pair gran/luding/omp: (\d+) thread\(s\) per MPI task", open(path).read())
    return int(m.group(1)) if m else None


def test_default_is_a_thread_per_grains_per_thread_up_to_the_cores_of_the_process():
    """docs/pair_gran_luding.md, "Threads": the scenes' beds of a few hundred
    grains run on one thread, a large scene on every core the process has."""
    cores = len(os.sched_getaffinity(0))
    assert thread_count(None) == cores == available_cores()
    assert thread_count(None, grains=436) == 1
    assert thread_count(None, grains=2 * GRAINS_PER_THREAD - 1) == 1
    assert thread_count(None, grains=2 * GRAINS_PER_THREAD) == min(2, cores)
    assert thread_count(None, grains=10**9) == cores
    assert omp_cmdargs(1) == []
    assert omp_cmdargs(3) == ["-sf", "omp", "-pk", "omp", "3"]


def test_impact_on_two_threads_is_the_serial_impact_bit_for_bit(tmp_path):
    """One contact: its force is summed by one thread, so the restitution of a
    sticky impact is the serial one exactly; the run used gran/luding/omp."""
    p = mc.Params.reference(damping=5e-3, adhesion="reversible", fa=5e-7, kca=100.0)
    log = str(tmp_path / "log.impact")
    threaded = mc.impact(p, A, RHO, 0.05, threads=2, log=log)
    serial = mc.impact(p, A, RHO, 0.05)
    assert _omp_threads_in_log(log) == 2
    assert threaded.e == serial.e and threaded.dmax == serial.dmax


def test_ase_calculator_on_threads_gives_the_serial_forces(tmp_path):
    """27 touching grains of the LAMMPS backend with threads=2 and threads=1:
    forces and energy within 1e-13 of the largest (measured 2e-16: the same
    sums in another order)."""
    rng = np.random.default_rng(4)
    grid = np.array([[i, j, k] for i in range(3) for j in range(3) for k in range(3)], float)
    radius = A * rng.uniform(0.95, 1.05, len(grid))
    x = grid * 1.98 * A + rng.normal(0.0, 0.01 * A, grid.shape)
    v = rng.normal(0.0, 0.05, x.shape)
    p = mc.Params.reference(damping=5e-3, adhesion="reversible", fa=1e-4, kca=10.0)
    out = {}
    for threads in (1, 2):
        at = Atoms(f"H{len(x)}", positions=x, pbc=False)
        at.set_array("radius", radius)
        at.set_masses(sphere_mass(radius, RHO))
        at.set_velocities(v)
        log = str(tmp_path / f"log.{threads}")
        at.calc = LudingCalculator(p, backend="lammps", threads=threads, log=log)
        out[threads] = at.get_forces(), at.get_potential_energy()
        at.calc.close()    # one LAMMPS at a time (LAMMPS 2 Aug 2023 keeps plugins per process)
        assert _omp_threads_in_log(log) == (2 if threads == 2 else None)
    f1, f2 = out[1][0], out[2][0]
    assert np.count_nonzero(f1) > 0
    assert np.abs(f2 - f1).max() <= 1e-13 * np.abs(f1).max()
    assert abs(out[2][1] - out[1][1]) <= 1e-13 * abs(out[1][1])


def test_threaded_crosscheck_still_matches_the_reference_engine():
    """The crosscheck's packing (friction, rolling and twisting) with LAMMPS on
    2 threads: forces and history every step against the reference engine
    within its tolerance (1e-10 relative), the free run within its bound."""
    rep = crosscheck("packing", n=120, steps=120, threads=2, friction=True, rolling=True,
                     require_branches=False)
    assert rep.passed, rep.failures


@pytest.mark.slow
def test_threaded_mesh_crosscheck_still_matches_the_reference_engine():
    """``crosscheck --scene mesh`` (12 grains in a turning drum of triangles, the
    full law) with LAMMPS on 2 threads: the mesh's force and torque on each
    grain and the fix's global vector (the drum's force and torque, the
    contacts) against the reference engine at every step within the serial
    check's bound, 1e-12 (measured on 1, 2 and 4 threads alike: 7.1e-14 force,
    3.6e-14 torque over 1500 steps)."""
    rep = mesh_crosscheck(steps=1500, threads=2)
    assert rep.passed and rep.contact_steps > 200 and rep.most_contacts >= 2, rep


def test_drum_passes_its_threads_on_and_keeps_the_serial_run(tmp_path):
    """The drum of triangles (150 grains, 0.2 turns) on 2 threads runs
    gran/luding/omp and the mesh wall's fix wall/gran/luding/omp on 2 threads
    and says so (``result.threads``, the summary); its samples follow the
    serial run's: the same number of grain-drum contacts at every sample, and
    over the first 30 of 40 samples the torque on the drum within 1e-8 of its
    largest value.  The threads sum each grain's forces in another order: the
    difference starts at round-off (0 to 4e-17 over the first 23 samples)
    and the flow amplifies it like any perturbation, by about 7x a sample
    (measured: 9.6e-11 at sample 30, 1.4e-3 at sample 40), so the last
    samples are not compared."""
    log = str(tmp_path / "log.drum")
    cfg = DrumConfig(n=150, spin_up=0.15, measure=0.05)
    threaded = drum(cfg, threads=2, log=log)
    text = open(log).read()
    assert "pair gran/luding/omp: 2 thread(s) per MPI task" in text
    assert "fix wall/gran/luding/omp mc_drum: 2 thread(s) per MPI task" in text
    assert threaded.threads == 2 and threaded.summary()["threads"] == 2
    serial = drum(cfg, threads=1)
    assert serial.threads == 1
    assert np.count_nonzero(serial.contacts) > 20
    assert np.array_equal(threaded.contacts, serial.contacts)
    scale = np.abs(serial.torque).max()
    assert np.abs(threaded.torque[:30] - serial.torque[:30]).max() <= 1e-8 * scale


def test_pack_passes_its_threads_on_and_reports_them(tmp_path):
    """A small pour on 2 threads runs gran/luding/omp on 2 threads and says so
    (``result.threads``, the summary); its bed is a bed like the serial one:
    phi within 0.035 of the serial pour of the same seed (the pour amplifies
    round-off like a new seed; seed-to-seed standard deviation of these beds
    0.007, tests/test_packing.py: 5 sigma of a difference of two)."""
    log = str(tmp_path / "log.pack")
    small = dict(n=200, floor_cells=5, seed=1)
    threaded = packing.pack(threads=2, log=log, **small)
    assert _omp_threads_in_log(log) == 2
    assert threaded.threads == 2 and threaded.summary()["threads"] == 2
    serial = packing.pack(threads=1, **small)
    assert serial.threads == 1
    assert abs(threaded.packing_fraction - serial.packing_fraction) < 0.035
