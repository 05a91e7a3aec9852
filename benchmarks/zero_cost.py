"""Optional terms cost nothing when off: the plain kernel against a build
that has no damping, adhesion or friction code at all.

Builds ludingplugin.so a second time with -DLUDING_NORMAL_ONLY=ON (only the
linear, no-damping, no-adhesion, no-friction kernel exists; the law has the
optional code preprocessed away) and runs the chute (benchmarks/chute.py's
input, gran/luding normal-only) with the installed plugin and with that
build, alternating, reporting the LAMMPS Pair times.

    python benchmarks/zero_cost.py [--steps 1000] [--repeats 5]

With ``--before REV`` the plugin of this tree and that of git revision REV
(``git archive REV``) are both built here the same way, and the chute runs the styles of
``--styles`` (benchmarks/chute.py's names; default "luding friction"): a term
added since REV costs nothing in scenes that do not use it if the two agree.

    python benchmarks/zero_cost.py --before 0703e1e^ --styles "luding friction"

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


def build_plugin(source, build, *options):
    """Configure and build ludingplugin.so from ``source`` into ``build`` (Release, as
    ``pip install .`` builds it); returns the build directory."""
    subprocess.run(["cmake", "-S", source, "-B", build, f"-DPython_EXECUTABLE={sys.executable}",
                    "-DCMAKE_BUILD_TYPE=Release", *options], check=True,
                   stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", build], check=True, stdout=subprocess.DEVNULL)
    return build


def build_minimal(workdir):
    return build_plugin(ROOT, os.path.join(workdir, "build-normal-only"),
                        "-DLUDING_NORMAL_ONLY=ON")


def build_revision(rev, workdir):
    """The plugin of git revision ``rev`` of this repository."""
    source = os.path.join(workdir, "source-" + re.sub(r"[^A-Za-z0-9]", "_", rev))
    os.makedirs(source)
    archive = subprocess.run(["git", "-C", ROOT, "archive", rev], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", source], input=archive, check=True)
    return build_plugin(source, os.path.join(workdir, "build-" + os.path.basename(source)))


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
    ap.add_argument("--before", metavar="REV", default=None,
                    help="compare with the plugin of this git revision instead of the "
                         "normal-only build")
    ap.add_argument("--styles", nargs="+", default=None,
                    help="chute styles (with --before; default: luding friction)")
    args = ap.parse_args(argv)
    if args.styles and not args.before:
        ap.error("--styles needs --before (the normal-only build has only 'luding normal')")
    installed = os.path.join(os.path.dirname(mesocontact.__file__), "plugins")
    with tempfile.TemporaryDirectory() as workdir:
        if args.before:   # both built here the same way: only the source differs
            plugins = {"this tree": build_plugin(ROOT, os.path.join(workdir, "build-this")),
                       f"plugin of {args.before}": build_revision(args.before, workdir)}
            styles = args.styles or ["luding friction"]
        else:
            plugins = {"installed (all kernels)": installed,
                       "LUDING_NORMAL_ONLY build": build_minimal(workdir)}
            styles = ["luding normal"]
        for style in styles:
            for static in (False, True):
                path = os.path.join(workdir, "in.chute")
                with open(path, "w") as fh:
                    fh.write(chute.chute_input(*chute.STYLES[style], args.steps, (1, 1, 1),
                                               static))
                times = {k: [] for k in plugins}
                for _ in range(args.repeats):   # alternate the plugins run by run
                    for k, plugin in plugins.items():
                        times[k].append(pair_time(plugin, path, workdir))
                med = {k: statistics.median(v) for k, v in times.items()}
                a, b = med.values()
                print(f"{style}: chute {'static' if static else 'dynamic'}, {args.steps} steps, "
                      f"{args.repeats} alternating repeats, Pair time (median):")
                for k, v in times.items():
                    print(f"  {k:26s} {med[k]:.4f} s   runs {', '.join(f'{t:.4f}' for t in v)}")
                print(f"  difference {100.0 * (a - b) / b:+.2f}%", flush=True)


if __name__ == "__main__":
    main()
