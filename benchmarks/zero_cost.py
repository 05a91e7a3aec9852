"""Optional terms cost nothing when off: the plain kernel against a build
that has no damping, adhesion or friction code at all.

Builds ludingplugin.so a second time with -DLUDING_NORMAL_ONLY=ON (only the
linear, no-damping, no-adhesion, no-friction kernel exists; the law has the
optional code preprocessed away) and runs the chute (benchmarks/chute.py's
input, gran/luding normal-only) with the installed plugin and with that
build, alternating, reporting the LAMMPS Pair times.

    python benchmarks/zero_cost.py [--steps 1000] [--repeats 5]

Runs LAMMPS's own binary from the wheel (lammps/lmp) with LAMMPS_PLUGIN_PATH
set to one plugin directory at a time, so exactly one gran/luding is loaded.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import re
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chute  # noqa: E402

import lammps  # noqa: E402,F401  (the entry point makes our plugin visible)
import mesocontact  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LMP_BINARY = os.path.join(os.path.dirname(lammps.__file__), "lmp")


def mpich_libdir():
    for f in importlib.metadata.files("mpich"):
        if f.name == "libmpi.so.12":
            return os.path.dirname(str(f.locate()))
    raise SystemExit("the mpich wheel is not installed")


def build_minimal(workdir):
    build = os.path.join(workdir, "build-normal-only")
    subprocess.run(["cmake", "-S", ROOT, "-B", build, f"-DPython_EXECUTABLE={sys.executable}",
                    "-DLUDING_NORMAL_ONLY=ON"], check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", build], check=True, stdout=subprocess.DEVNULL)
    return build


def pair_time(plugin_dir, input_path, workdir):
    env = dict(os.environ, LAMMPS_PLUGIN_PATH=plugin_dir, LD_LIBRARY_PATH=mpich_libdir())
    log = os.path.join(workdir, "log.zero")
    subprocess.run([LMP_BINARY, "-in", input_path, "-log", log, "-screen", "none"], check=True,
                   env=env, cwd=workdir)
    return float(re.search(r"^Pair\s*\|\s*([0-9.eE+-]+)", open(log).read(), re.M).group(1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    installed = os.path.join(os.path.dirname(mesocontact.__file__), "plugins")
    with tempfile.TemporaryDirectory() as workdir:
        minimal = build_minimal(workdir)
        for static in (False, True):
            path = os.path.join(workdir, "in.chute")
            with open(path, "w") as fh:
                fh.write(chute.chute_input(*chute.STYLES["luding normal"], args.steps, (1, 1, 1),
                                           static))
            times = {"installed (all kernels)": [], "LUDING_NORMAL_ONLY build": []}
            for _ in range(args.repeats):
                times["installed (all kernels)"].append(pair_time(installed, path, workdir))
                times["LUDING_NORMAL_ONLY build"].append(pair_time(minimal, path, workdir))
            med = {k: statistics.median(v) for k, v in times.items()}
            a, b = med.values()
            print(f"chute {'static' if static else 'dynamic'}, {args.steps} steps, "
                  f"{args.repeats} alternating repeats, Pair time (median):")
            for k, v in times.items():
                print(f"  {k:26s} {med[k]:.4f} s   runs {', '.join(f'{t:.4f}' for t in v)}")
            print(f"  difference {100.0 * (a - b) / b:+.2f}%")


if __name__ == "__main__":
    main()
