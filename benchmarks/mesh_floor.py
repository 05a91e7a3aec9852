"""Cost per wall contact of a triangle-mesh floor (fix wall/gran/luding ... mesh)
against ``zplane``, for meshes of 2 and of ~200,000 triangles.

The box scene of benchmarks/walls.py (a jittered simple-cubic stack of unit
grains, 1.5 % overlap with the floor, pair gran/luding normal only) on a floor
alone: ``zplane 0 NULL``, or an STL floor of

- ``mesh 2``: two triangles covering the stack's footprint;
- ``mesh 200k fine``: 316 x 316 squares (199,712 triangles) on the same footprint,
  triangles a tenth of a grain across (a grain's near list then holds the
  triangles within the skin of its foot);
- ``mesh 200k wide``: 316 x 316 squares of two grain diameters (199,712
  triangles), the stack on a corner of it (the same grains and contacts; the
  rest of the mesh is never visited).

Static: no integration, every floor evaluates the same 900 contacts each step
(the lists are built once, at setup).  (With integration this stack springs
apart off every floor alike, leaving no contacts to divide by.)  The LAMMPS
``Modify`` time per step and contact, runs alternating, medians, ratios
against ``zplane`` of the same session.

    python benchmarks/mesh_floor.py [--steps 1000] [--repeats 3] [--threads 1 2]

--threads runs each floor with -sf omp -pk omp T for every T given
(fix wall/gran/luding/omp: the grains of the floor's lists, or of the
group for ``zplane``, shared among the threads) and prints each floor's
Modify speed-up against its own 1-thread runs, with the 1-minute load
average before the runs.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

import lammps  # noqa: F401  (the mesocontact entry point: plugin path, libmpi)
import walls
from alternate import alternate, medians, omp_args, split_threads, thread_speedups, threaded_names

from mesocontact.meshes import grid_square, write_stl

LMP = os.path.join(os.path.dirname(sys.executable), "lmp")
LAW = "200000 1000000 50000 0.05"


def floors(side, workdir):
    """{name: wall-style words}; writes the STL files."""
    out = {"zplane": "zplane 0 NULL"}
    lo, hi = -1.0, side + 1.0
    for name, tris in (("mesh 2", grid_square(lo, hi, lo, hi, 1)),
                       ("mesh 200k fine", grid_square(lo, hi, lo, hi, 316)),
                       ("mesh 200k wide", grid_square(lo, lo + 632.0, lo, lo + 632.0, 316))):
        path = os.path.join(workdir, name.replace(" ", "_") + ".stl")
        write_stl(path, tris, binary=True)
        out[name] = f"mesh {path}"
    return out


def box_input(floor, steps, side, height, static):
    """walls.py's box scene with the floor alone, given by its wall-style words."""
    text = walls.box_input(f"wall/gran/luding {LAW}", steps, side, height, static)
    lines = [line for line in text.splitlines() if not line.startswith(("fix sidex",
                                                                        "fix sidey",
                                                                        "thermo "))]
    text = "\n".join(lines).replace("zplane 0 NULL", floor)
    return text.replace(f"run {steps}", "thermo_style custom step f_floor[3] f_floor[7]\n"
                        f"thermo_modify norm no\nthermo {max(steps, 1)}\nrun {steps}") + "\n"


def run_once(floor, steps, side, height, workdir, static, threads=None):
    path = os.path.join(workdir, "in.floor")
    with open(path, "w") as fh:
        fh.write(box_input(floor, steps, side, height, static))
    log = os.path.join(workdir, "log.floor")
    subprocess.run([LMP, "-in", path, "-log", log, "-screen", "none"] + omp_args(threads),
                   check=True, cwd=workdir)
    text = open(log).read()
    modify = float(re.search(r"^Modify\s*\|\s*([0-9.eE+-]+)", text, re.M).group(1))
    rows = re.findall(r"^\s*(\d+)\s+([-0-9.eE+]+)\s+([0-9.eE+]+)\s*$", text, re.M)
    contacts = float(rows[-1][2])
    return modify, contacts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--side", type=int, default=30)
    ap.add_argument("--height", type=int, default=30)
    ap.add_argument("--mode", choices=("static",), default="static")
    ap.add_argument("--floors", nargs="*", default=None,
                    help="the floors to run (default all: zplane, 'mesh 2', 'mesh 200k fine', "
                         "'mesh 200k wide')")
    ap.add_argument("--threads", type=int, nargs="*", default=[],
                    help="OpenMP thread counts (-sf omp -pk omp T) to compare")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    modes = (args.mode,)
    report = {}
    with tempfile.TemporaryDirectory() as workdir:
        walls = floors(args.side, workdir)
        names = args.floors or list(walls)
        variants = threaded_names(names, args.threads)
        for mode in modes:
            loads = []

            def run(variant):
                loads.append(os.getloadavg()[0])
                name, threads = split_threads(variant)
                return run_once(walls[name], args.steps, args.side, args.height, workdir,
                                mode == "static", threads)
            times, info = alternate(variants, args.repeats, run)
            speedup = thread_speedups(times, args.threads)
            print(f"mesh floor, {mode}, {args.steps} steps, {args.repeats} alternating repeats")
            rows = []
            for name, (med, _) in medians(times, "zplane").items():
                # the ratio to zplane on the same thread count
                _, threads = split_threads(name)
                base = "zplane" + (f" @{threads}" if threads else "")
                ratio = med / statistics.median(times[base]) if base in times else float("nan")
                per = med / (args.steps * info[name]) * 1e9
                rows.append(dict(floor=name, modify_s=med, contacts=info[name], ns_per_contact=per,
                                 ratio=ratio, runs=times[name], speedup=speedup.get(name)))
                speed = f"  speed-up {speedup[name]:5.3f}" if name in speedup else ""
                print(f"  {name:22s} Modify {med:8.4f} s  contacts {info[name]:6.0f}  "
                      f"{per:7.1f} ns/contact-step  ratio to zplane {ratio:5.2f}{speed}")
            print(f"  1-minute load average before the runs: {min(loads):.2f} to {max(loads):.2f}")
            report[mode] = dict(rows=rows, load=[min(loads), max(loads)])
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
