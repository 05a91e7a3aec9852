"""Print what the plugin build needs to know about the PyPI ``lammps`` wheel
that this Python sees (CMakeLists.txt, wheel route; docs/install.md).

Supported: the stable wheels 2023.8.2.x, 2024.8.29.x and 2025.7.22.x.  They
differ in three ways that matter to a plugin:

* the C++ string ABI: 2023 and 2024 are manylinux2014 builds with the old
  libstdc++ ABI (``_GLIBCXX_USE_CXX11_ABI=0``), 2025 uses the new one; read
  from the mangled names liblammps exports, not guessed from the version;
* MPI: 2025 links the ``mpich`` wheel (``lammps[mpi]``), 2023 and 2024 bundle
  their own MPICH inside ``lammps.libs/`` and ship no ``mpi.h``: all are MPICH
  ABI, so the ``mpich`` wheel's ``mpi.h`` serves each (a build requirement);
* the compile definitions of their CMake package (``LAMMPS_SMALLBIG``, ...).

In pip's isolated build environment the wheels live in a temporary overlay,
not under sys.prefix, so we ask the installed distributions themselves.
Output: one ``KEY=value`` line each, read by CMakeLists.txt.  Exit status 1
with a message on stderr when something is missing.
"""

import importlib.metadata as metadata
import importlib.util
import os
import re
import sys

MONTHS = "Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split()
OLDEST = 20230802


def fail(message):
    print(f"locate_lammps: {message}", file=sys.stderr)
    raise SystemExit(1)


def wheel_file(dist, name):
    try:
        files = metadata.files(dist) or []
    except metadata.PackageNotFoundError:
        fail(f"the '{dist}' distribution is not installed in {sys.prefix}")
    for f in files:
        if f.name == name:
            return os.path.realpath(f.locate())
    fail(f"the {dist} distribution has no file {name}")


def version_number(package_dir):
    """LAMMPS's own version number (YYYYMMDD) as the wheel's __init__.py states it."""
    with open(os.path.join(package_dir, "__init__.py")) as fh:
        m = re.search(r"^__version__\s*=\s*(\d{8})\s*$", fh.read(), re.M)
    if m:
        return int(m.group(1))
    y, mo, d = (int(x) for x in metadata.version("lammps").split(".")[:3])
    return y * 10000 + mo * 100 + d


def cxx11_abi(library):
    """1 if liblammps exports LAMMPS_NS functions with std::__cxx11 strings, 0 if
    with the old COW strings; utils::trim is in every LAMMPS since 2020."""
    with open(library, "rb") as fh:
        data = fh.read()
    if b"_ZN9LAMMPS_NS5utils4trimERKNSt7__cxx1112basic_string" in data:
        return 1
    if b"_ZN9LAMMPS_NS5utils4trimERKSs" in data:
        return 0
    fail(f"cannot tell the C++ string ABI of {library} (no LAMMPS_NS::utils::trim)")


def compile_definitions(cmake_dir):
    with open(os.path.join(cmake_dir, "LAMMPS_Targets.cmake")) as fh:
        m = re.search(r'INTERFACE_COMPILE_DEFINITIONS\s+"([^"]*)"', fh.read())
    return m.group(1) if m else "LAMMPS_SMALLBIG"


def main():
    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        fail(f"no 'lammps' module in {sys.executable}")
    package_dir = os.path.dirname(spec.origin)
    include = os.path.join(package_dir, "include", "lammps")
    library = os.path.join(package_dir, "liblammps.so.0")
    cmake_dir = os.path.join(package_dir, "cmake", "LAMMPS")
    if not os.path.exists(os.path.join(include, "pair.h")) or not os.path.exists(library):
        fail(f"the lammps module at {package_dir} is not a PyPI wheel (no include/lammps/pair.h "
             "or liblammps.so.0): a LAMMPS built from source is built against with "
             "-DLAMMPS_SOURCE_DIR=<its src/> (docs/install.md)")
    number = version_number(package_dir)
    if number < OLDEST:
        fail(f"LAMMPS {number} is older than the oldest supported version, 2 Aug 2023")
    year, month, day = number // 10000, number // 100 % 100, number % 100
    print(f"LAMMPS_VERSION_NUMBER={number}")
    print(f"LAMMPS_VERSION_STRING={day} {MONTHS[month - 1]} {year}")
    print(f"LAMMPS_INCLUDE={include}")
    print(f"LAMMPS_DEFINES={compile_definitions(cmake_dir)}")
    print(f"LAMMPS_CXX11_ABI={cxx11_abi(library)}")
    print("MPI_INCLUDE=" + os.path.dirname(wheel_file("mpich", "mpi.h")))


if __name__ == "__main__":
    main()
