"""Where threads start to pay: `mesocontact pack` pours of growing size on 1
and 2 threads.

Each size pours n grains onto a rough floor whose side grows with sqrt(n),
so the bed keeps its height (about 10 grains) and the step count stays
about the same; the runs alternate sizes and thread counts, and the wall
time of each pour (LAMMPS's loop, PackResult.wall_time) is compared with
its own 1-thread runs.  This is what sets the scenes' default thread count
(mesocontact.engines.threads.GRAINS_PER_THREAD; BENCHMARKS.md, "Threads").

    python benchmarks/pour_threads.py [--sizes 400 1600 6400] [--threads 1 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics

from alternate import alternate
from mesocontact.scenes.packings import packing

# a 400-grain bed on the default 6 x 6 floor is about 10 grains high
GRAINS_PER_FLOOR_CELL = 400 / 36


def pour(n, threads):
    cells = max(6, round(math.sqrt(n / GRAINS_PER_FLOOR_CELL)))
    result = packing.pack(n=n, floor_cells=cells, seed=1, threads=threads)
    return result.wall_time, result.steps


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[400, 1600, 6400])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    names = [(n, t) for n in args.sizes for t in args.threads]
    load = os.getloadavg()[0]
    times, steps = alternate(names, args.repeats, lambda name: pour(*name))
    print(f"pours, {args.repeats} alternating repeats; wall time (median); "
          f"1-minute load average before: {load:.2f}, after: {os.getloadavg()[0]:.2f}")
    for n in args.sizes:
        base = statistics.median(times[(n, args.threads[0])])
        for t in args.threads:
            med = statistics.median(times[(n, t)])
            print(f"  n {n:6d}  threads {t}  {med:8.3f} s  steps {steps[(n, t)]:6d}  "
                  f"{t} / {args.threads[0]} threads {med / base:.3f}")


if __name__ == "__main__":
    main()
