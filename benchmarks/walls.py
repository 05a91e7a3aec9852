"""Wall cost of fix wall/gran/luding against LAMMPS's fix wall/gran hooke/history.

A box of grains (a jittered simple-cubic stack, 1.5 % overlap between
neighbours) sits on a floor between four side walls: `zplane 0 NULL`,
`xplane 0 L`, `yplane 0 L`, three fixes.  The grains interact through the
same pair style in every run (gran/luding, normal only), so the runs differ
only in their wall fixes; the LAMMPS "Modify" time of each run is read from
its log.  Runs alternate between the wall styles in one session; ratios are
against wall/gran hooke/history measured in the same session.

Two modes:
- static: no time integration, every wall style evaluates the same
  configuration each step (the same grains touching the walls): the Modify
  time is the wall fixes' alone, the cost of one evaluation;
- dynamic: gravity and fix nve/sphere, the stack settles and presses on the
  floor; Modify then also holds nve/sphere and gravity (the same for every
  style).

    python benchmarks/walls.py [--steps 1000] [--repeats 3] [--side 30] [--height 30]
                               [--threads 1 2]

--threads runs each wall law with -sf omp -pk omp T for every T given:
wall/gran/luding/omp and pair gran/luding/omp between the grains;
LAMMPS's fix wall/gran has no /omp version and stays serial (its pair,
nve/sphere and gravity do take /omp).  Ratios are then against
hooke/history with the same T, and each law's Modify and Loop (the whole
step) speed-ups against its own 1-thread runs.

Parameters: hooke/history kn = 2e5, gamma_n = 50 (mass-scaled), mu = 0.5 as
in LAMMPS's bench/in.chute; wall/gran/luding k1 = kn, kp = 5 k1, kc = k1/4,
phi_f = 0.05, and where on damping 13.09 and tangential kt = 2/7 kn, mu = 0.5
(the chute benchmark's set, BENCHMARKS.md).  Not part of the test suite.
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

import lammps  # noqa: F401  (runs the mesocontact entry point: LAMMPS_PLUGIN_PATH, libmpi)
from alternate import alternate, medians, omp_args, split_threads, thread_speedups, threaded_names

LMP = os.path.join(os.path.dirname(sys.executable), "lmp")

WALLS = {
    "hooke/history": "wall/gran hooke/history 200000.0 NULL 50.0 NULL 0.5 0",
    "luding normal": "wall/gran/luding 200000 1000000 50000 0.05",
    "luding friction": "wall/gran/luding 200000 1000000 50000 0.05 damping 13.09 "
                       "tangential 57142.857 0.5 0",
    "luding adhesion": "wall/gran/luding 200000 1000000 50000 0.05 "
                       "adhesion reversible 1.0 10000",
}


def box_input(wall, steps, side, height, static):
    """The box scene with the given wall law (the words after 'fix ID all')."""
    length = side * 1.0
    motion = "" if static else "fix g all gravity 1.0 vector 0 0 -1\nfix nve all nve/sphere\n"
    return f"""units lj
atom_style sphere
boundary f f f
newton off
comm_modify vel yes
lattice sc 1.0
region box block 0 {length!r} 0 {length!r} 0 {height + 2.0!r} units box
create_box 1 box
region stack block 0 {length - 0.5!r} 0 {length - 0.5!r} 0 {height - 0.5!r} units box
create_atoms 1 region stack
displace_atoms all move 0.5 0.5 0.5 units box
set group all diameter 1.015
set group all density 1.0
displace_atoms all random 0.004 0.004 0.004 4187 units box
pair_style gran/luding
pair_coeff * * 200000 1000000 50000 0.05
neighbor 0.1 bin
neigh_modify every 1 delay 0
timestep 0.0001
fix floor all {wall} zplane 0 NULL
fix sidex all {wall} xplane 0 {length!r}
fix sidey all {wall} yplane 0 {length!r}
{motion}thermo {max(1, steps // 10)}
run {steps}
"""


def run_once(variant, steps, side, height, workdir, static):
    name, threads = split_threads(variant)
    path = os.path.join(workdir, "in.walls")
    with open(path, "w") as fh:
        fh.write(box_input(WALLS[name], steps, side, height, static))
    log = os.path.join(workdir, "log.walls")
    subprocess.run([LMP, "-in", path, "-log", log, "-screen", "none"] + omp_args(threads),
                   check=True, cwd=workdir)
    text = open(log).read()
    modify = float(re.search(r"^Modify\s*\|\s*([0-9.eE+-]+)", text, re.M).group(1))
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
    atoms = int(re.search(r"Loop time of .* with (\d+) atoms", text).group(1))
    return modify, loop, atoms


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--side", type=int, default=30, help="grains along x and y")
    ap.add_argument("--height", type=int, default=30, help="grains along z")
    ap.add_argument("--styles", nargs="*", default=list(WALLS))
    ap.add_argument("--mode", choices=("dynamic", "static", "both"), default="both")
    ap.add_argument("--threads", type=int, nargs="*", default=[],
                    help="OpenMP thread counts (-sf omp -pk omp T) to compare")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    variants = threaded_names(args.styles, args.threads)

    modes = ("dynamic", "static") if args.mode == "both" else (args.mode,)
    report = dict(steps=args.steps, side=args.side, height=args.height, modes={})
    for mode in modes:
        loops = {v: [] for v in variants}
        loads = []
        with tempfile.TemporaryDirectory() as workdir:
            def run(variant):
                loads.append(os.getloadavg()[0])
                modify, *rest = run_once(variant, args.steps, args.side, args.height, workdir,
                                         mode == "static")
                loops[variant].append(rest[0])
                return modify, rest
            times, info = alternate(variants, args.repeats, run)
        print(f"walls, box {args.side}x{args.side}x{args.height} ({info[variants[0]][1]} grains) "
              f"{mode}, {args.steps} steps, {args.repeats} alternating repeats; Modify time (median)")
        modify_speedup = thread_speedups(times, args.threads)
        loop_speedup = thread_speedups(loops, args.threads)
        rows = []
        for name, (med, _) in medians(times, "hooke/history").items():
            _, threads = split_threads(name)
            base = "hooke/history" + (f" @{threads}" if threads else "")
            ratio = med / statistics.median(times[base]) if base in times else float("nan")
            loop = statistics.median(loops[name])
            rows.append(dict(style=name, modify_s=med, runs=times[name], ratio=ratio,
                             loop_s=loop, loop_runs=loops[name],
                             modify_speedup=modify_speedup.get(name),
                             loop_speedup=loop_speedup.get(name)))
            speed = (f"  speed-up modify {modify_speedup[name]:5.3f} loop {loop_speedup[name]:5.3f}"
                     if name in modify_speedup else "")
            print(f"  {name:22s} {med:8.4f} s  ratio {ratio:5.3f}  loop {loop:8.3f} s{speed}")
        print(f"  1-minute load average before the runs: {min(loads):.2f} to {max(loads):.2f}")
        report["modes"][mode] = dict(rows=rows, load=[min(loads), max(loads)])
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
