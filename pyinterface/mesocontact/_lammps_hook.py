"""Entry point ``lammps.plugins``: called by ``import lammps``.

The PyPI ``lammps`` package calls every function registered under this entry
point when it is imported (``lammps/executable.py``) and joins the directories
they return into ``LAMMPS_PLUGIN_PATH``; LAMMPS then loads every
``*plugin.so`` found there at start-up, so ``pair_style gran/luding`` needs
no ``plugin load`` line.

``liblammps.so`` from the wheel cannot find ``libmpi.so.12`` on its own (its
RPATH misses the environment's ``lib/``); the ``lmp`` command sets
``LD_LIBRARY_PATH`` for its subprocess, but an in-process
``lammps.lammps()`` needs the library loaded globally first. We do that here,
because this hook runs before any LAMMPS instance is opened.
"""

import ctypes
import importlib.metadata
import os

_PLUGIN_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plugins")
_mpi_handle = None


def _load_mpi_globally():
    global _mpi_handle
    if _mpi_handle is not None:
        return
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        return  # a LAMMPS without the mpich wheel brings its own MPI
    for f in files:
        if f.name == "libmpi.so.12":
            _mpi_handle = ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
            return


def plugin_dir():
    """Return the directory holding ``ludingplugin.so`` (and load MPI)."""
    _load_mpi_globally()
    return _PLUGIN_DIR
