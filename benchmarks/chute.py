"""Pair cost of gran/luding against LAMMPS's own granular styles on the chute.

LAMMPS's own benchmark (bench/in.chute, 32,000 grains flowing down a rough
frozen base, shipped in the lammps wheel) is run with each pair style for the
same number of steps, alternating the styles in one session, and the LAMMPS
"Pair" time of each run is read from its log.  Ratios are against
gran/hooke/history measured in the same session.

    python benchmarks/chute.py [--steps 1000] [--repeats 3] [--replicate 1 1 1] [--np 1]
                               [--threads 1 2]

--threads runs each style with -sf omp -pk omp T for every T given
(gran/luding/omp, gran/hooke/history/omp, ...), alternating styles and
thread counts run by run; ratios are then against hooke/history with the
same T, and the speed-ups of each style's Pair and Loop (the whole step)
against its own 1-thread runs.

Parameters: gran/hooke/history as in bench/in.chute (kn = 2e5, gamma_n = 50
mass-scaled, mu = 0.5, no tangential damping); granular hooke the same
(eta_n0 = 50 with damping mass_velocity, tangential linear_history kt = 2/7
kn, x_gamma_t = 0, mu = 0.5), with rolling sds kR = kt, gammaR = 0, muR = 0.1
and twisting marshall (its coefficients follow from the tangential ones);
gran/luding with k1 = kn, kp = 5 k1, kc = k1/4, phi_f = 0.05, and, where on,
gamma_n = 50 * m_eff (13 for unit grains: the same damping force), fa = 1,
kca = 1e4 (reach 1e-4), tangential kt = 2/7 kn, mu = 0.5, gamma_t = 0, rolling
kr = kt, mu_r = 0.1, gamma_r = 0 and twisting ko = kt, mu_o = 0.1, gamma_o = 0.
Not part of the test suite.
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

BENCH = os.path.join(os.path.dirname(lammps.__file__), "share", "lammps", "bench")
LMP = os.path.join(os.path.dirname(sys.executable), "lmp")
MPIRUN = os.path.join(os.path.dirname(sys.executable), "mpirun")

STYLES = {
    "hooke/history": ("pair_style gran/hooke/history 200000.0 NULL 50.0 NULL 0.5 0",
                      "pair_coeff * *"),
    "granular hooke": ("pair_style granular",
                       "pair_coeff * * hooke 200000.0 50.0 tangential linear_history 57142.857 0.0 0.5 "
                       "damping mass_velocity"),
    "granular rolling+twisting": ("pair_style granular",
                                  "pair_coeff * * hooke 200000.0 50.0 tangential linear_history "
                                  "57142.857 0.0 0.5 rolling sds 57142.857 0.0 0.1 "
                                  "twisting marshall damping mass_velocity"),
    "luding normal": ("pair_style gran/luding", "pair_coeff * * 200000 1000000 50000 0.05"),
    "luding damping": ("pair_style gran/luding",
                       "pair_coeff * * 200000 1000000 50000 0.05 damping 13.09"),
    "luding adhesion": ("pair_style gran/luding",
                        "pair_coeff * * 200000 1000000 50000 0.05 adhesion reversible 1.0 10000"),
    "luding friction": ("pair_style gran/luding",
                        "pair_coeff * * 200000 1000000 50000 0.05 damping 13.09 "
                        "tangential 57142.857 0.5 0"),
    "luding rolling+twisting": ("pair_style gran/luding",
                                "pair_coeff * * 200000 1000000 50000 0.05 damping 13.09 "
                                "tangential 57142.857 0.5 0 rolling 57142.857 0.1 0 "
                                "twisting 57142.857 0.1 0"),
}


def chute_input(pair_style, pair_coeff, steps, replicate, static=False):
    """bench/in.chute with the given pair style.  static: no gravity and no
    time integration, so every style evaluates the same configuration (the
    same neighbours and contacts) each step: the cost per evaluation, free of
    how each law changes the flow (with dynamics the contact count differs
    between laws; it is reported)."""
    motion = "" if static else "fix 1 all gravity 1.0 chute 26.0\nfix 3 active nve/sphere\n"
    return f"""units lj
atom_style sphere
boundary p p fs
newton off
comm_modify vel yes
read_data {os.path.join(BENCH, 'data.chute')}
replicate {' '.join(str(r) for r in replicate)}
{pair_style}
{pair_coeff}
neighbor 0.1 bin
neigh_modify every 1 delay 0
timestep 0.0001
group bottom type 2
group active subtract all bottom
neigh_modify exclude group bottom bottom
fix 2 bottom freeze
{motion}compute contacts all contact/atom
compute ncontacts all reduce sum c_contacts
thermo_style custom step c_ncontacts
thermo_modify norm yes
thermo {max(1, steps // 10)}
run {steps}
"""


def run_once(variant, steps, replicate, nprocs, workdir, static=False):
    name, threads = split_threads(variant)
    path = os.path.join(workdir, "in.chute")
    with open(path, "w") as fh:
        fh.write(chute_input(*STYLES[name], steps, replicate, static))
    log = os.path.join(workdir, "log.chute")
    cmd = [LMP, "-in", path, "-log", log, "-screen", "none"] + omp_args(threads)
    if nprocs > 1:
        cmd = [MPIRUN, "-np", str(nprocs)] + cmd
    subprocess.run(cmd, check=True, cwd=workdir)
    text = open(log).read()
    pair = float(re.search(r"^Pair\s*\|\s*([0-9.eE+-]+)", text, re.M).group(1))
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
    neighs = int(re.search(r"Total # of neighbors = (\d+)", text).group(1))
    # mean contacts per grain over the thermo lines of the run
    block = re.search(r"^\s*Step\s+c_ncontacts\s*\n(.*?)^Loop time", text, re.M | re.S).group(1)
    contacts = [float(line.split()[1]) for line in block.splitlines() if len(line.split()) == 2]
    return pair, loop, neighs, statistics.mean(contacts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--replicate", type=int, nargs=3, default=(1, 1, 1))
    ap.add_argument("--np", type=int, default=1, dest="nprocs")
    ap.add_argument("--styles", nargs="*", default=list(STYLES))
    ap.add_argument("--mode", choices=("dynamic", "static", "both"), default="both")
    ap.add_argument("--threads", type=int, nargs="*", default=[],
                    help="OpenMP thread counts (-sf omp -pk omp T) to compare")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    variants = threaded_names(args.styles, args.threads)

    modes = ("dynamic", "static") if args.mode == "both" else (args.mode,)
    report = dict(steps=args.steps, replicate=args.replicate, np=args.nprocs, modes={})
    for mode in modes:
        loops = {v: [] for v in variants}
        loads = []
        with tempfile.TemporaryDirectory() as workdir:
            def run(variant):
                loads.append(os.getloadavg()[0])
                pair, *rest = run_once(variant, args.steps, args.replicate, args.nprocs, workdir,
                                       mode == "static")
                loops[variant].append(rest[0])
                return pair, rest
            times, info = alternate(variants, args.repeats, run)
        print(f"chute x{tuple(args.replicate)} {mode}, {args.steps} steps, np {args.nprocs}, "
              f"{args.repeats} alternating repeats; Pair time (median)")
        pair_speedup = thread_speedups(times, args.threads)
        loop_speedup = thread_speedups(loops, args.threads)
        rows = []
        for name, med in medians(times, "hooke/history").items():
            _, threads = split_threads(name)
            base = "hooke/history" + (f" @{threads}" if threads else "")
            ratio = med[0] / statistics.median(times[base]) if base in times else float("nan")
            loop = statistics.median(loops[name])
            rows.append(dict(style=name, pair_s=med[0], runs=times[name], ratio=ratio,
                             loop_s=loop, loop_runs=loops[name], neighbors=info[name][1],
                             contacts_per_grain=info[name][2],
                             pair_speedup=pair_speedup.get(name),
                             loop_speedup=loop_speedup.get(name)))
            speed = (f"  speed-up pair {pair_speedup[name]:5.3f} loop {loop_speedup[name]:5.3f}"
                     if name in pair_speedup else "")
            print(f"  {name:28s} {med[0]:8.4f} s  ratio {ratio:5.3f}  loop {loop:8.3f} s"
                  f"  neighbours {info[name][1]:7d}  contacts/grain {info[name][2]:.3f}{speed}")
        print(f"  1-minute load average before the runs: {min(loads):.2f} to {max(loads):.2f}")
        report["modes"][mode] = dict(rows=rows, load=[min(loads), max(loads)])
    if args.json:
        print(json.dumps(report))


if __name__ == "__main__":
    main()
