"""How LAMMPS finds this package's plugin (docs/install.md).

``pip install .`` puts ``ludingplugin.so`` (and ``luding_styles.so``, which it
loads) into ``mesocontact/plugins/``, with ``built_for.txt`` naming the LAMMPS
version they were built for.  LAMMPS loads every ``*plugin.so`` of the folders
on ``LAMMPS_PLUGIN_PATH`` when an instance starts.  Two ways put ours there:

* the ``lammps.plugins`` entry point, :func:`plugin_dir`: the ``lmp`` command
  of every supported wheel calls it, and so does ``import lammps`` in the 2025
  wheel (not in 2023 and 2024), joining the folders returned into
  ``LAMMPS_PLUGIN_PATH``;
* :func:`prepare`, which :func:`mesocontact.engines.lammps.open_lammps` calls
  before every instance it starts, for any LAMMPS Python module; after the
  instance is up, :func:`require_styles` checks that the styles are there
  (``plugin load`` where the folder came too late) or says why not.

Our folder is offered only to the LAMMPS the plugin was built for (a plugin
loaded into another version would refuse to run anyway, luding_plugin.cpp),
and only when no folder of the user's ``LAMMPS_PLUGIN_PATH`` holds a
ludingplugin.so of its own: LAMMPS keeps the first plugin of a name it
loads, and the 2025 wheel puts the entry points' folders first.

``liblammps.so`` of the 2025 wheel cannot find ``libmpi.so.12`` of the
``mpich`` wheel by itself (its RPATH misses the environment's ``lib/``); the
``lmp`` command sets ``LD_LIBRARY_PATH`` for itself, but an in-process
``lammps.lammps()`` needs the library loaded globally first.  Only that
wheel: the 2023 and 2024 wheels bundle their own MPI, a source build links
its own, and a second MPI in the process would break both.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import sys

PLUGIN_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plugins")
PLUGIN_FILE = os.path.join(PLUGIN_DIR, "ludingplugin.so")
_BUILT_FOR = os.path.join(PLUGIN_DIR, "built_for.txt")
_mpi_handle = None


class PluginMismatch(RuntimeError):
    """The LAMMPS at hand has no ``gran/luding`` built for it."""


def built_for() -> tuple[int, str] | None:
    """(YYYYMMDD, "22 Jul 2025"): the LAMMPS the bundled plugin was built for,
    or None when this package carries no plugin (installed with
    LUDING_BUILD_PLUGIN=OFF, or run from the source tree)."""
    try:
        with open(_BUILT_FOR) as fh:
            number, text = fh.read().strip().split(" ", 1)
    except (OSError, ValueError):
        return None
    return int(number), text


def _installed_lammps() -> tuple[int, str] | None:
    """(YYYYMMDD, "2024.8.29.3.0") of the ``lammps`` distribution of this
    environment (a wheel, or LAMMPS's own Python module installed with pip),
    or None when there is none to read."""
    try:
        text = importlib.metadata.version("lammps")
        year, month, day = (int(x) for x in text.split(".")[:3])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return None
    return year * 10000 + month * 100 + day, text


def mismatch_message(lammps_version: int, lammps_text: str) -> str:
    """Why the bundled plugin is not offered to a LAMMPS of ``lammps_version``."""
    ours = built_for()
    where = f"mesocontact at {os.path.dirname(PLUGIN_DIR)}"
    if ours is None:
        built = ("carries no plugin (installed with LUDING_BUILD_PLUGIN=OFF for a LAMMPS with "
                 "the styles compiled in, or run from a source tree)")
    else:
        built = f"carries a plugin built for LAMMPS {ours[1]} ({ours[0]})"
    return (f"{where} {built}, but this is LAMMPS {lammps_text}: reinstall mesocontact for this "
            "LAMMPS (pip install --no-build-isolation <mesocontact source>, README 'Your own "
            "LAMMPS'), or put a ludingplugin.so built for it on LAMMPS_PLUGIN_PATH")


def _users_plugin() -> str | None:
    """A folder on the user's ``LAMMPS_PLUGIN_PATH`` that holds a ludingplugin.so
    of its own (a build for their LAMMPS, docs/install.md): it goes first."""
    for folder in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(":"):
        if folder and os.path.realpath(folder) != os.path.realpath(PLUGIN_DIR) and \
                os.path.exists(os.path.join(folder, "ludingplugin.so")):
            return folder
    return None


def _matches_installed() -> bool:
    """True unless the environment's ``lammps`` is known to differ from our build."""
    ours, installed = built_for(), _installed_lammps()
    return ours is not None and (installed is None or installed[0] == ours[0])


def _offer_ours() -> bool:
    """Offer our folder: the plugin fits this LAMMPS and the user has none of their own
    (the 2025 wheel puts the entry points' folders before the user's)."""
    return _matches_installed() and _users_plugin() is None


def _links_mpich_wheel() -> bool:
    """True for a ``lammps`` wheel built against the ``mpich`` wheel (its ``mpi``
    extra: 2025 on); the 2023 and 2024 wheels bundle their MPI, and LAMMPS's own
    Python module of a source build finds the MPI it was linked with."""
    try:
        requires = importlib.metadata.requires("lammps") or []
    except importlib.metadata.PackageNotFoundError:
        return False
    return any(r.replace(" ", "").startswith("mpich;") and "extra" in r for r in requires)


def _load_mpi_globally() -> None:
    global _mpi_handle
    if _mpi_handle is not None or not _links_mpich_wheel():
        return
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        return
    for f in files:
        if f.name == "libmpi.so.12":
            _mpi_handle = ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
            return


def plugin_dir() -> str:
    """Entry point ``lammps.plugins``: our plugin folder (and MPI loaded), or
    "" with a note on stderr when the plugin was built for another LAMMPS."""
    _load_mpi_globally()
    if _offer_ours():
        return PLUGIN_DIR
    installed = _installed_lammps()
    if _users_plugin() is None and built_for() is not None and installed is not None:
        print(f"mesocontact: not loaded: {mismatch_message(*installed)}", file=sys.stderr)
    return ""


def prepare() -> None:
    """Before a LAMMPS instance starts: MPI loaded, our folder on
    ``LAMMPS_PLUGIN_PATH`` (after the user's folders) if it fits and the user
    brings no ludingplugin.so of their own."""
    _load_mpi_globally()
    if not _offer_ours():
        return
    folders = [p for p in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(":") if p]
    if PLUGIN_DIR not in folders:
        os.environ["LAMMPS_PLUGIN_PATH"] = ":".join(folders + [PLUGIN_DIR])


def require_styles(lmp) -> None:
    """Make sure ``lmp`` has ``pair_style gran/luding`` and ``fix wall/gran/luding``:
    ``plugin load`` ours if it was built for this LAMMPS and not loaded yet,
    else raise :class:`PluginMismatch` saying what was built for what."""
    if lmp.has_style("pair", "gran/luding") and lmp.has_style("fix", "wall/gran/luding"):
        return
    ours = built_for()
    if ours is not None and ours[0] == lmp.version():
        lmp.command(f"plugin load {PLUGIN_FILE}")
        if lmp.has_style("pair", "gran/luding"):
            return
        # LAMMPS keeps one list of loaded plugins per process; before 22 Jul
        # 2025 it registers a plugin's styles only in the instance that loaded
        # it first, and ignores the same plugin for every other one
        raise PluginMismatch(
            f"LAMMPS {lmp.version()} (mesocontact's plugin was built for it) registered no "
            "gran/luding in this instance: before LAMMPS 22 Jul 2025 a plugin's styles go "
            "only to the first LAMMPS instance of a process that loads it. Close the other "
            "LAMMPS instances (lmp.close()) before opening this one")
    raise PluginMismatch(mismatch_message(lmp.version(), f"version {lmp.version()}"))
