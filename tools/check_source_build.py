"""mesocontact on a LAMMPS built from source with OpenMPI (docs/install.md,
routes 3 and 4), as a cluster user would have it.

1. LAMMPS's sources from Debian's source package (a private apt
   configuration under WORKDIR, so the system's apt state stays as it is;
   the ``orig`` tarball is enough where a suite's ``.dsc`` is missing):
   suite sid for 4 Jul 2026, trixie for 4 Feb 2025.
2. OpenMPI from apt (``libopenmpi-dev openmpi-bin``) when ``mpicxx`` is not
   there yet (needs root; otherwise install it first).
3. A LAMMPS with GRANULAR, PLUGIN, OPENMP, MPI and shared libraries, built
   with its own CMake (cached in WORKDIR: built once, 5-16 minutes on 2
   cores; ccache is used when installed).
4. Route 3: ``cmake -S . -B <plugin> -DLAMMPS_SOURCE_DIR=<lammps>/src``, then
   - ``mpirun -np 1`` and ``-np 2`` of that ``lmp`` with LAMMPS_PLUGIN_PATH on
     examples/in.impact (the same e);
   - plugins built wrong on purpose (other integer sizes, the MPI stubs, the
     MPICH headers of the ``mpich`` wheel) must be refused by name;
   - a virtual environment with that LAMMPS's own Python module and
     mesocontact built against the tree (``pip install --no-build-isolation
     -C cmake.define.LAMMPS_SOURCE_DIR=...``) runs ``pytest -m compat``, its
     ``lmp`` and ``mpirun`` being that LAMMPS's and OpenMPI's, and the plugins
     tools/check_wheels.py built for the wheels (if it ran) to be refused.
5. Route 4: the same tree with ``lammps_src/`` copied into ``src/``, built
   again: ``lmp -h`` lists both styles, and a virtual environment with its
   Python module and mesocontact without a plugin (``-C
   cmake.define.LUDING_BUILD_PLUGIN=OFF``) runs ``pytest -m compat``.

    python tools/check_source_build.py [--workdir build/source] [--lammps 20260704|20250204]

Prints a table (also WORKDIR/summary.md); exit status 1 if a step failed.
"""

from __future__ import annotations

import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tarfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_wheels import ROOT, Step, venv_env  # noqa: E402

SUITES = {"20260704": "sid", "20250204": "trixie"}
LAMMPS_OPTIONS = ["-DCMAKE_BUILD_TYPE=Release", "-DPKG_GRANULAR=on", "-DPKG_PLUGIN=on",
                  "-DPKG_OPENMP=on", "-DBUILD_OMP=on", "-DBUILD_MPI=on",
                  "-DBUILD_SHARED_LIBS=on"]
OPENMPI_AS_ROOT = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def apt_options(workdir):
    base = os.path.join(workdir, "apt")
    return [f"-o=Dir::Etc::sourcelist={base}/sources.list", "-o=Dir::Etc::sourceparts=-",
            f"-o=Dir::State::Lists={base}/lists", f"-o=Dir::Cache={base}/cache"]


def lammps_tree(step, workdir, number):
    """The unpacked LAMMPS tree of version ``number`` (YYYYMMDD), fetched once."""
    tree = os.path.join(workdir, f"lammps-{number}")
    if os.path.exists(os.path.join(tree, "src", "version.h")):
        return tree
    base = os.path.join(workdir, "apt")
    for sub in ("lists/partial", "cache/archives/partial"):
        os.makedirs(os.path.join(base, sub), exist_ok=True)
    with open(os.path.join(base, "sources.list"), "w") as fh:
        fh.write("deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] "
                 f"http://deb.debian.org/debian {SUITES[number]} main\n")
    step.run("apt-update", ["apt-get", *apt_options(workdir), "update"])
    downloads = os.path.join(workdir, "downloads")
    os.makedirs(downloads, exist_ok=True)
    # the .dsc may be gone from the mirror; the orig tarball comes anyway
    step.run("apt-source", ["apt-get", *apt_options(workdir), "source", "--download-only",
                            "lammps"], cwd=downloads, judge=False)
    tarballs = glob.glob(os.path.join(downloads, f"lammps_{number}*.orig.tar.*"))
    if not tarballs:
        raise SystemExit(f"no lammps_{number} orig tarball in {downloads} (see its logs)")
    unpack = tree + ".unpack"
    shutil.rmtree(unpack, ignore_errors=True)
    with tarfile.open(tarballs[0]) as tar:
        tar.extractall(unpack)
    found = [os.path.dirname(os.path.dirname(p))
             for p in glob.glob(os.path.join(unpack, "**", "src", "version.h"), recursive=True)]
    os.rename(min(found, key=len), tree)
    shutil.rmtree(unpack, ignore_errors=True)
    return tree


def ensure_openmpi(step):
    if shutil.which("mpicxx") and "Open MPI" in subprocess.run(
            ["mpirun", "--version"], capture_output=True, text=True).stdout:
        return True
    if os.geteuid() != 0:
        raise SystemExit("needs OpenMPI (mpicxx, mpirun): apt-get install libopenmpi-dev openmpi-bin")
    return step.run("apt-openmpi", ["apt-get", "install", "-y", "-q", "libopenmpi-dev",
                                    "openmpi-bin"])[0]


def build_lammps(step, name, tree, build, ccache_base):
    """LAMMPS from ``tree`` into ``build``: configured once, then built
    incrementally (a no-op when nothing changed)."""
    options = list(LAMMPS_OPTIONS)
    env = dict(os.environ)
    if shutil.which("ccache"):
        options.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        env.update(CCACHE_BASEDIR=ccache_base, CCACHE_DIR=os.path.join(ccache_base, "ccache"))
    configured = os.path.exists(os.path.join(build, "CMakeCache.txt")) or step.run(
        f"{name}-configure", ["cmake", "-S", os.path.join(tree, "cmake"), "-B", build, *options],
        env=env)[0]
    return configured and step.run(f"{name}-build", ["cmake", "--build", build,
                                                     f"-j{os.cpu_count()}"], env=env,
                                   timeout=7200)[0]


def build_plugin(step, name, tree, build, *options):
    shutil.rmtree(build, ignore_errors=True)
    return (step.run(f"{name}-configure", ["cmake", "-S", ROOT, "-B", build,
                                           f"-DLAMMPS_SOURCE_DIR={tree}/src", *options])[0]
            and step.run(f"{name}-build", ["cmake", "--build", build, f"-j{os.cpu_count()}"])[0])


def impact_e(step, name, lmp, nproc, plugin_dir, workdir):
    env = dict(os.environ, **OPENMPI_AS_ROOT, LAMMPS_PLUGIN_PATH=plugin_dir or "")
    ok, out = step.run(name, ["mpirun", "-np", str(nproc), lmp, "-in",
                              os.path.join(ROOT, "examples", "in.impact"), "-log", "none"],
                       env=env, cwd=workdir)
    found = re.search(r"chi = \S+ +e = (\S+)", out)
    return found.group(1) if ok and found else None


def python_env(step, name, venv, tree, liblammps, workdir, install_args):
    """A venv with the LAMMPS Python module of ``liblammps`` and mesocontact."""
    shutil.rmtree(venv, ignore_errors=True)
    py = os.path.join(venv, "bin", "python")
    env = venv_env(venv)
    wheels = os.path.join(workdir, f"{name}-wheels")
    os.makedirs(wheels, exist_ok=True)
    return (step.run(f"{name}-venv", [sys.executable, "-m", "venv", venv])[0]
            and step.run(f"{name}-lammps-python",
                         [py, os.path.join(tree, "python", "install.py"), "-p",
                          os.path.join(tree, "python", "lammps"), "-l", liblammps, "-w", wheels,
                          "-v", os.path.join(tree, "src", "version.h")], env=env, cwd=wheels)[0]
            and step.run(f"{name}-build-requirements", [py, "-m", "pip", "install",
                                                       "scikit-build-core"], env=env)[0]
            and step.run(f"{name}-mesocontact", [py, "-m", "pip", "install",
                                                "--no-build-isolation", *install_args,
                                                ".[test]"], env=env)[0])


def compat_subset(step, name, venv, lmp_dir, plugin_dir, others):
    env = venv_env(venv)
    env["MESOCONTACT_OTHER_PLUGINS"] = os.pathsep.join(others)
    env.update(OPENMPI_AS_ROOT)
    env["PATH"] = os.pathsep.join([env["PATH"].split(os.pathsep)[0], lmp_dir,
                                   *env["PATH"].split(os.pathsep)[1:]])
    if plugin_dir:
        env["LAMMPS_PLUGIN_PATH"] = plugin_dir
    ok, out = step.run(f"{name}-pytest-compat", [os.path.join(venv, "bin", "python"), "-m",
                                                "pytest", "-m", "compat", "-q", "-rs", "-p",
                                                "no:cacheprovider"], env=env)
    return out.strip().splitlines()[-1] if out.strip() else "no output"


def refusals(step, tree, workdir, lmp, number):
    """Plugins built wrong on purpose, each refused with its reason named."""
    rows = []
    cases = [("bigbig", ["-DLAMMPS_SIZES=bigbig"], "other integer sizes"),
             ("stubs", ["-DBUILD_MPI=off"], "MPI stubs")]
    mpich = os.path.join(workdir, "venv-mpich")
    if step.run("mpich-venv", [sys.executable, "-m", "venv", mpich])[0] and step.run(
            "mpich-wheel", [os.path.join(mpich, "bin", "pip"), "install", "mpich"])[0]:
        cases.append(("mpich", [f"-DMPI_CXX_COMPILER={mpich}/bin/mpicxx"], "runs with Open MPI"))
    for label, options, expected in cases:
        build = os.path.join(workdir, f"plugin-{number}-{label}")
        if not build_plugin(step, f"plugin-{label}", tree, build, *options):
            rows.append((f"refuses a {label} plugin", "build failed"))
            continue
        env = dict(os.environ, **OPENMPI_AS_ROOT, LAMMPS_PLUGIN_PATH=build)
        _, out = step.run(f"refuse-{label}", ["mpirun", "-np", "2", lmp, "-in",
                                              os.path.join(ROOT, "examples", "in.impact"),
                                              "-log", "none"], env=env, cwd=workdir,
                          should_fail=True)
        good = "cannot run in this LAMMPS" in out and expected in out and "chi =" not in out
        if not good:
            step.failed.append(f"refuse-{label}")
        line = next((x for x in out.splitlines() if "cannot run in this LAMMPS" in x), "")
        rows.append((f"refuses a plugin built with {' '.join(options)}",
                     ("ok: " if good else "FAILED: ") + line[:160]))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workdir", default=os.path.join(ROOT, "build", "source"))
    ap.add_argument("--lammps", default="20260704", choices=sorted(SUITES))
    ap.add_argument("--wheels-workdir", default=os.path.join(ROOT, "build", "wheels"),
                    help="tools/check_wheels.py's WORKDIR: the plugins it built for the wheels "
                         "(if there) must be refused by this LAMMPS too")
    args = ap.parse_args()
    # a cluster user's shell: the system's Open MPI, not the mpicxx and mpirun
    # that the mpich wheel of an activated virtual environment puts first
    venv = os.environ.pop("VIRTUAL_ENV", None)
    if venv:
        os.environ["PATH"] = os.pathsep.join(
            p for p in os.environ.get("PATH", "").split(os.pathsep) if not p.startswith(venv))
    args.other_plugins = sorted(glob.glob(os.path.join(
        args.wheels_workdir, "venv-2*", "lib", "python*", "site-packages", "mesocontact",
        "plugins")))
    workdir = os.path.abspath(args.workdir)
    step = Step(workdir)
    rows = []
    number = args.lammps

    tree = lammps_tree(step, workdir, number)
    if not ensure_openmpi(step):
        return 1
    host = os.path.join(workdir, f"lammps-{number}-host")
    if not build_lammps(step, "lammps-host", tree, host, workdir):
        return 1
    mpi = subprocess.run(["mpirun", "--version"], capture_output=True, text=True).stdout.split("\n")[0]
    rows.append(("LAMMPS", f"{number} from Debian {SUITES[number]}, {mpi}, shared, PLUGIN"))

    # ---- route 3: the plugin against the tree
    plugin = os.path.join(workdir, f"plugin-{number}")
    if build_plugin(step, "plugin", tree, plugin):
        lmp = os.path.join(host, "lmp")
        e1 = impact_e(step, "route3-in.impact-np1", lmp, 1, plugin, workdir)
        e2 = impact_e(step, "route3-in.impact-np2", lmp, 2, plugin, workdir)
        if e1 is None or e1 != e2:
            step.failed.append("route3-in.impact")
        rows.append(("route 3: mpirun -np 1 / -np 2 lmp -in examples/in.impact", f"e = {e1} / {e2}"))
        rows += refusals(step, tree, workdir, lmp, number)
        venv = os.path.join(workdir, f"venv-route3-{number}")
        if python_env(step, "route3", venv, tree, os.path.join(host, "liblammps.so"), workdir,
                      ["-C", f"cmake.define.LAMMPS_SOURCE_DIR={tree}/src"]):
            rows.append(("route 3: pytest -m compat (its lmp, OpenMPI mpirun)",
                         compat_subset(step, "route3", venv, host, plugin, args.other_plugins)))
        else:
            rows.append(("route 3: Python environment", "install failed"))

    # ---- route 4: the styles compiled into LAMMPS
    intree = os.path.join(workdir, f"lammps-{number}-intree-src")
    if not os.path.exists(os.path.join(intree, "src", "version.h")):
        shutil.rmtree(intree, ignore_errors=True)
        shutil.copytree(tree, intree, symlinks=True, copy_function=os.link)   # hard links
    for path in glob.glob(os.path.join(ROOT, "lammps_src", "*.[ch]*")):
        target = os.path.join(intree, "src", os.path.basename(path))
        if os.path.exists(target):
            os.remove(target)
        shutil.copy2(path, target)
    built = os.path.join(workdir, f"lammps-{number}-intree")
    if build_lammps(step, "lammps-intree", intree, built, workdir):
        ok, out = step.run("route4-lmp-h", [os.path.join(built, "lmp"), "-h"])
        listed = all(re.search(rf"\b{re.escape(s)}\b", out) for s in ("gran/luding",
                                                                     "wall/gran/luding"))
        if not listed:
            step.failed.append("route4-styles")
        rows.append(("route 4: lmp -h lists gran/luding and wall/gran/luding", str(listed)))
        e1 = impact_e(step, "route4-in.impact-np2", os.path.join(built, "lmp"), 2, None, workdir)
        rows.append(("route 4: mpirun -np 2 lmp -in examples/in.impact", f"e = {e1}"))
        venv = os.path.join(workdir, f"venv-route4-{number}")
        if python_env(step, "route4", venv, intree, os.path.join(built, "liblammps.so"), workdir,
                      ["-C", "cmake.define.LUDING_BUILD_PLUGIN=OFF"]):
            rows.append(("route 4: pytest -m compat (its lmp, OpenMPI mpirun)",
                         compat_subset(step, "route4", venv, built, None, args.other_plugins)))
        else:
            rows.append(("route 4: Python environment", "install failed"))

    return step.finish(("check", "result"), rows)


if __name__ == "__main__":
    sys.exit(main())
