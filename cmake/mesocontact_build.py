"""PEP 517 build backend: scikit-build-core, with the LAMMPS to build against
chosen here (pyproject.toml names this module; docs/install.md).

The plugin must be built for the LAMMPS it will run in.  In pip's isolated
build environment that LAMMPS is a build requirement, so this backend adds
it to scikit-build-core's own requirements:

* the ``lammps`` wheel already installed in the environment pip installs
  into (2023.8.2.x, 2024.8.29.x, 2025.7.22.x, ...), the same version, so that
  a plain ``pip install .`` over it builds for it and leaves it in place;
* else the default, ``lammps[mpi]==2025.7.22.4.0``;
* nothing with ``-C cmake.define.LAMMPS_SOURCE_DIR=<lammps>/src`` (a source
  tree: CMakeLists.txt's source route) or ``-C
  cmake.define.LUDING_BUILD_PLUGIN=OFF`` (no plugin: a LAMMPS with the styles
  compiled in).

pyproject.toml lists the ``mpich`` wheel as well: its ``mpi.h`` serves every
wheel (all are MPICH ABI; 2023 and 2024 ship no ``mpi.h``).  Without build isolation
(``--no-build-isolation``) none of this runs: CMake builds against the
``lammps`` of the environment, whatever its version.
"""

from __future__ import annotations

import json
import subprocess
import sys

from scikit_build_core.build import *  # noqa: F401,F403 - the other hooks, unchanged
from scikit_build_core.build import get_requires_for_build_editable as _requires_editable
from scikit_build_core.build import get_requires_for_build_wheel as _requires_wheel

DEFAULT_LAMMPS = "lammps[mpi]==2025.7.22.4.0"
OLDEST = (2023, 8, 2)

# run by the environment's own interpreter with -I: pip's isolation hides
# that environment's site-packages from this process, not from a fresh one
_PROBE = r"""
import importlib.metadata as m, importlib.util as u, json, os
spec = u.find_spec("lammps")
out = {}
if spec is not None and spec.origin:
    try:
        out["version"] = m.version("lammps")
    except m.PackageNotFoundError:
        out["version"] = None
    out["path"] = os.path.dirname(spec.origin)
    out["wheel"] = os.path.exists(os.path.join(out["path"], "include", "lammps", "pair.h"))
print(json.dumps(out))
"""


def _installed_lammps() -> dict:
    try:
        out = subprocess.run([sys.executable, "-I", "-c", _PROBE], capture_output=True,
                             text=True, timeout=60, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])
    except (OSError, subprocess.SubprocessError, ValueError, IndexError):
        return {}


def lammps_requirements(config_settings=None) -> list[str]:
    """The LAMMPS (and mpi.h) requirements of a wheel build; see the module text."""
    settings = config_settings or {}
    defined = {k.lower().rsplit("cmake.define.", 1)[-1]: str(v).lower()
               for k, v in settings.items() if "cmake.define." in k.lower()}
    if "lammps_source_dir" in defined or defined.get("luding_build_plugin") in ("off", "0", "false", "no"):
        return []
    found = _installed_lammps()
    if not found:
        return [DEFAULT_LAMMPS]
    version, where = found.get("version"), found.get("path")
    if not found.get("wheel"):
        raise SystemExit(
            f"mesocontact: the lammps module at {where} is not a PyPI wheel (no headers): for a "
            "LAMMPS built from source, give its tree: pip install --no-build-isolation . "
            "-C cmake.define.LAMMPS_SOURCE_DIR=<lammps>/src (docs/install.md)")
    try:
        date = tuple(int(x) for x in version.split(".")[:3])
    except (AttributeError, ValueError):
        date = ()
    if len(date) != 3 or date < OLDEST:
        raise SystemExit(
            f"mesocontact: this environment has lammps {version} ({where}); the oldest LAMMPS "
            "supported is 2 Aug 2023 (2023.8.2.x). Install a supported one, e.g. "
            f"pip install '{DEFAULT_LAMMPS}', then pip install . again")
    return [f"lammps=={version}"]


def get_requires_for_build_wheel(config_settings=None):
    return list(_requires_wheel(config_settings)) + lammps_requirements(config_settings)


def get_requires_for_build_editable(config_settings=None):
    return list(_requires_editable(config_settings)) + lammps_requirements(config_settings)
