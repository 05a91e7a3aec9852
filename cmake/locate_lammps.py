"""Print where the PyPI `lammps` and `mpich` wheels keep what the plugin build needs.

In pip's isolated build environment both wheels live in a temporary overlay,
not under sys.prefix, so we ask the installed distributions themselves.
Output: one `KEY=path` line each, read by CMakeLists.txt.
"""
import importlib.metadata as metadata
import importlib.util
import os


def wheel_file(dist, name):
    for f in metadata.files(dist) or []:
        if f.name == name:
            return os.path.realpath(f.locate())
    raise SystemExit(f"locate_lammps: the {dist} wheel has no file {name}")


lammps_dir = os.path.dirname(importlib.util.find_spec("lammps").origin)
print("LAMMPS_CMAKE_DIR=" + os.path.join(lammps_dir, "cmake", "LAMMPS"))
print("LAMMPS_WHEEL_INCLUDE=" + os.path.join(lammps_dir, "include", "lammps"))
print("MPICH_INCLUDE=" + os.path.dirname(wheel_file("mpich", "mpi.h")))
print("MPICH_MPICXX=" + wheel_file("mpich", "mpicxx"))
print("MPICH_LIBDIR=" + os.path.dirname(wheel_file("mpich", "libmpi.so.12")))
