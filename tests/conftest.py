"""Shared test fixtures: the paper's reference grains (model.md sec. 9)."""

import math
import os
import shutil
import sys

import pytest

REFERENCE_RADIUS = 1.1e-3                       # m
REFERENCE_DENSITY = 2000.0                      # kg/m^3
REFERENCE_MASS = 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY
REFERENCE_MR = REFERENCE_MASS / 2.0             # two equal grains: 5.575e-6 kg


def venv_command(name):
    """A console script of the environment running the tests (lmp, mpirun, mesocontact)."""
    path = os.path.join(os.path.dirname(sys.executable), name)
    if os.path.exists(path):
        return path
    found = shutil.which(name)
    if found is None:
        pytest.fail(f"'{name}' is not installed next to {sys.executable} nor on PATH")
    return found
