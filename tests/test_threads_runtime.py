"""The /omp styles bring no OpenMP runtime of their own, and a build without
OpenMP still runs them, on one thread.

The plugin is loaded into processes that have their runtime already (the
wheels bundle a renamed libgomp; a source-built LAMMPS links the system's):
a second runtime in one process would keep two thread pools.  So the plugin
links none, and its calls into the runtime are weak, resolved from the
process (docs/pair_gran_luding.md, "Threads").
"""

import importlib.metadata
import os
import re
import subprocess
import sys

import lammps
import numpy as np
import pytest

import mesocontact
from conftest import venv_command

ROOT = os.path.join(os.path.dirname(__file__), os.pardir)
PLUGINS = os.path.join(os.path.dirname(mesocontact.__file__), "plugins")
# the loader LAMMPS opens and the styles it opens after its checks (docs/install.md)
LIBRARIES = [os.path.join(PLUGINS, name) for name in ("ludingplugin.so", "luding_styles.so")]
RUNTIME = re.compile(r"lib(gomp|omp|iomp5)[-.\w]*\.so")

SCENE = """\
units si
atom_style sphere
boundary f f f
comm_modify vel yes
region box block -0.004 0.004 -0.004 0.004 0 0.008
create_box 1 box
lattice sc 0.00198
create_atoms 1 region box
set group all diameter 0.002
set group all density 2000
velocity all create 1e-6 5 dist gaussian
pair_style gran/luding
pair_coeff * * 100 500 100 0.05 damping 2e-3 tangential 80 0.4 1e-3
fix floor all wall/gran/luding 100 500 100 0.05 tangential 80 0.4 1e-3 zplane 0 NULL
fix nve all nve/sphere
timestep 5e-6
run 20
write_dump all custom {dump} id x y z fx fy fz tqx tqy tqz modify format float %.17g sort id
"""


def test_the_plugin_links_no_openmp_runtime_and_calls_it_weakly():
    """No libgomp, libomp or libiomp5 among the needed libraries of the
    plugin's two libraries, and every OpenMP entry point the styles call
    (GOMP_*, omp_*, __kmpc_*) is a weak undefined symbol ('w' in nm):
    resolved from the process, or absent."""
    calls = []
    for library in LIBRARIES:
        needed = subprocess.run(["readelf", "-d", library], capture_output=True, text=True,
                                check=True).stdout
        libs = re.findall(r"\(NEEDED\).*\[(.*)\]", needed)
        assert libs and not [lib for lib in libs if RUNTIME.search(lib)], (library, libs)
        undefined = subprocess.run(["nm", "-D", "--undefined-only", library],
                                   capture_output=True, text=True, check=True).stdout
        calls += [line.split() for line in undefined.split("\n")
                  if re.search(r"\b(GOMP_|omp_|__kmpc_)", line)]
    assert {name for _, name in calls} >= {"GOMP_parallel", "omp_get_thread_num"}, calls
    assert all(kind == "w" for kind, _ in calls), calls


def test_threaded_run_in_process_keeps_one_openmp_runtime(tmp_path):
    """LAMMPS in a fresh Python (``open_lammps(threads=2)``: ``-sf omp -pk omp
    2``): the pair and wall styles run threaded (their log lines say 2
    threads) and the process maps exactly one OpenMP runtime, the one LAMMPS
    brought."""
    log = tmp_path / "log.lammps"
    code = f"""
import re
from mesocontact.engines.lammps import open_lammps
lmp = open_lammps(threads=2, log={str(log)!r})
lmp.commands_string({SCENE.format(dump=str(tmp_path / "atoms.dump"))!r})
lmp.close()
maps = open("/proc/self/maps").read()
print(sorted({{m.group(0) for m in re.finditer(r"/\\S*lib(gomp|omp|iomp5)[-.\\w]*\\.so[.\\d]*", maps)}}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    runtimes = eval(out.stdout.strip().splitlines()[-1])   # noqa: S307 - our own list
    text = log.read_text()
    assert "pair gran/luding/omp: 2 thread(s) per MPI task" in text
    assert "fix wall/gran/luding/omp floor: 2 thread(s) per MPI task" in text
    assert len(runtimes) == 1, runtimes
    assert os.path.dirname(lammps.__file__) in runtimes[0] or "lammps" in runtimes[0], runtimes


def _mpich_libdir():
    for f in importlib.metadata.files("mpich"):
        if f.name == "libmpi.so.12":
            return os.path.dirname(str(f.locate()))
    pytest.fail("the mpich wheel is not installed")


@pytest.mark.slow
def test_a_build_without_openmp_runs_the_omp_styles_serially(tmp_path):
    """The plugin configured with -DLUDING_OPENMP=OFF (as with a compiler
    without OpenMP): ``-sf omp -pk omp 2`` picks up gran/luding/omp and
    wall/gran/luding/omp, which warn once each that they run on one thread
    and give the serial styles' numbers bit for bit (the same loop)."""
    build = tmp_path / "build"
    # unoptimised: the test is about which code runs, and -O0 builds in a third of the time
    subprocess.run(["cmake", "-S", ROOT, "-B", str(build), f"-DPython_EXECUTABLE={sys.executable}",
                    "-DCMAKE_BUILD_TYPE=None", "-DCMAKE_CXX_FLAGS=-O0", "-DLUDING_OPENMP=OFF"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "-j2"], check=True, capture_output=True)
    lmp = os.path.join(os.path.dirname(lammps.__file__), "lmp")
    env = dict(os.environ, LAMMPS_PLUGIN_PATH=str(build), LD_LIBRARY_PATH=_mpich_libdir())
    (tmp_path / "in.scene").write_text(SCENE.format(dump="${dump}"))
    outs = {}
    for tag, extra in (("serial", []), ("omp", ["-sf", "omp", "-pk", "omp", "2"])):
        out = subprocess.run([lmp, "-in", "in.scene", "-var", "dump", f"atoms.{tag}",
                              "-log", "none", "-nocite"] + extra, env=env, cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0 and "ERROR" not in out.stdout, out.stdout[-2000:]
        outs[tag] = out.stdout
    warned = re.findall(r"WARNING: (.*?): 2 threads asked for \(package omp\), but mesocontact "
                        r"was built without OpenMP; running on 1 thread", outs["omp"])
    assert warned == ["pair gran/luding/omp", "fix wall/gran/luding/omp"], outs["omp"][-2000:]
    assert "pair gran/luding/omp: 1 thread(s) per MPI task" in outs["omp"]
    serial, omp = (np.loadtxt(tmp_path / f"atoms.{t}", skiprows=9) for t in ("serial", "omp"))
    assert np.count_nonzero(serial[:, 4:7]) > 0
    assert np.array_equal(serial, omp)


def test_threads_option_is_checked_by_name():
    """--threads takes an integer >= 1; the API's threads too, named in the error."""
    out = subprocess.run([venv_command("mesocontact"), "pack", "--threads", "0"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--threads" in out.stderr, out.stderr
    with pytest.raises(ValueError, match=r"threads \(2.5\) must be an integer >= 1"):
        mesocontact.impact(mesocontact.Params.reference(), 1.1e-3, 2000.0, 0.1, threads=2.5)
