"""Same chute, one rank and two: do the grains end up in the same place?

Runs benchmarks/chute.py's input (dynamic, gran/luding with the chosen law)
on 1 and on 2 MPI ranks, writes every grain's position and velocity at the
end, and prints the largest differences.  Two ranks sum the forces on a grain
in another order, so the runs agree to round-off at first and then drift
apart as round-off grows in a chaotic flow; a bug in the ghost or history
exchange shows up as differences of the order of the grain size instead.

    python benchmarks/ranks_agree.py [--steps 200] [--style "luding friction"]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chute  # noqa: E402


def final_state(style, steps, nprocs, workdir):
    dump = os.path.join(workdir, f"final.np{nprocs}")
    path = os.path.join(workdir, f"in.np{nprocs}")
    with open(path, "w") as fh:
        fh.write(chute.chute_input(*chute.STYLES[style], steps, (1, 1, 1)))
        fh.write(f"write_dump all custom {dump} id x y z vx vy vz modify sort id format float %.17g\n")
    cmd = [chute.LMP, "-in", path, "-log", "none", "-screen", "none"]
    if nprocs > 1:
        cmd = [chute.MPIRUN, "-np", str(nprocs)] + cmd
    subprocess.run(cmd, check=True, cwd=workdir)
    return np.loadtxt(dump, skiprows=9)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--style", default="luding friction", choices=list(chute.STYLES))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as workdir:
        one = final_state(args.style, args.steps, 1, workdir)
        two = final_state(args.style, args.steps, 2, workdir)
    assert np.array_equal(one[:, 0], two[:, 0]), "the two runs hold different grains"
    dx = np.abs(one[:, 1:4] - two[:, 1:4]).max()
    dv = np.abs(one[:, 4:7] - two[:, 4:7]).max()
    vmax = np.abs(one[:, 4:7]).max()
    print(f"{args.style}, chute, {args.steps} steps, np 1 vs np 2 ({len(one)} grains):")
    print(f"  max |dx| = {dx:.2e} (grain diameter 1), max |dv| = {dv:.2e} (largest speed {vmax:.3g})")


if __name__ == "__main__":
    main()
