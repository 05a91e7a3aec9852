"""Shared test fixtures: the paper's reference grains (docs/model.md sec. 9)."""

import functools
import math
import os
import shutil
import sys

import pytest

# Threads that wait for each other (OpenMP barriers in the /omp styles) sleep
# rather than spin: the suite shares 2 cores with other jobs, and spinning
# threads of two MPI ranks waited for each other's descheduled threads (one
# 1000-step run of tests/test_threads.py: 135 s spinning, 5 s passive).
# Set before any LAMMPS, and so its OpenMP runtime, is loaded.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

REFERENCE_RADIUS = 1.1e-3                       # m
REFERENCE_DENSITY = 2000.0                      # kg/m^3
REFERENCE_MASS = 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY
REFERENCE_MR = REFERENCE_MASS / 2.0             # two equal grains: 5.575e-6 kg


def closed_form_en(eta, beta, chi, unloading="linear"):
    """The paper's e_n: eq. 27 below the plastic limit (chi < 1), eqs. 28-29 beyond;
    with sqrt unloading eta chi becomes eta sqrt(chi); 0 where e_n^2 <= 0 (stuck)."""
    def en2_below(c):
        x = eta * (c if unloading == "linear" else math.sqrt(c))
        return 1.0 / (1.0 + x) - beta * x**2 / ((1.0 + x) * (1.0 + beta + x))

    en2 = en2_below(chi) if chi < 1.0 else 1.0 + (en2_below(1.0) - 1.0) / chi**2
    return math.sqrt(en2) if en2 > 0.0 else 0.0


def last_crossing(x, y, level):
    """x where y last passes through ``level`` along the sequence (linear
    interpolation between the two points that bracket it)."""
    k = max(n for n in range(len(y) - 1) if (y[n] - level) * (y[n + 1] - level) <= 0)
    return x[k] + (x[k + 1] - x[k]) * (level - y[k]) / (y[k + 1] - y[k])


@functools.lru_cache(maxsize=None)
def lammps_version():
    """The version number (YYYYMMDD) of this environment's LAMMPS."""
    import lammps
    with lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"]) as lmp:
        return lmp.version()


def reduce_local():
    """What ``compute reduce`` of a local vector needs: the ``inputs local``
    keyword from LAMMPS 7 Feb 2024 on (later versions refuse local inputs
    without it), nothing before (2 Aug 2023 has no such keyword)."""
    return " inputs local" if lammps_version() >= 20240207 else ""


def child_env():
    """The environment for a LAMMPS subprocess (``lmp``, ``mpirun -np N lmp``): this
    process's own, without what an in-process LAMMPS on Open MPI added to it.
    Open MPI's singleton MPI_Init sets OMPI_* and PMIX_* variables in the
    process; an mpirun that inherits them exits at once, without a word."""
    return {k: v for k, v in os.environ.items()
            if not (k.startswith("PMIX_") or (k.startswith("OMPI_")
                                              and not k.startswith("OMPI_ALLOW_RUN_AS_ROOT")))}


def venv_command(name):
    """A console script of the environment running the tests (lmp, mpirun, mesocontact)."""
    path = os.path.join(os.path.dirname(sys.executable), name)
    if os.path.exists(path):
        return path
    found = shutil.which(name)
    if found is None:
        pytest.fail(f"'{name}' is not installed next to {sys.executable} nor on PATH")
    return found


@pytest.fixture(scope="session")
def dense_scene(tmp_path_factory):
    """{adhesion mode: path of data.dense}: the sheared dense packing of two grain types
    (``lammps_helpers.shear_scene``), each mode prepared once per test session."""
    from lammps_helpers import shear_scene

    made = {}

    def get(adhesion):
        if adhesion not in made:
            d = tmp_path_factory.mktemp(f"dense_{adhesion}")
            shear_scene(d, adhesion)
            made[adhesion] = d / "data.dense"
        return made[adhesion]
    return get
