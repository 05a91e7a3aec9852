"""Throughput of the NumPy reference engine (mesocontact.engines.reference).

Contact evaluations per second (pairs in contact or in adhesion range, one
law evaluation each per step) for dense periodic packings of 1e3 to 1e5
grains (jittered cubic lattice, +-5% radii, the paper's reference contact:
plain, with reversible adhesion and damping, and with tangential friction on
top, the grains then spinning), and where the time goes (cProfile, adhesion
and damping).

    python benchmarks/reference_throughput.py [--steps 100] [--sizes 10 22 46] [--profile]

--sizes are lattice sides: 10^3, 22^3 = 10,648 and 46^3 = 97,336 grains.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np

from mesocontact.params import Params
from mesocontact.engines.reference import ReferenceEngine

A, RHO = 1.1e-3, 2000.0


STICKY = dict(damping=5e-3, adhesion="reversible", fa=5e-7)
LAWS = {
    "plain": {},
    "adhesion+damping": STICKY,
    "adh+damp+friction": dict(STICKY, kt=100.0 * 2 / 7, mu=0.5, gamma_t=1e-3),
}


def packing(side, law="adhesion+damping", seed=0):
    p = Params.reference(**LAWS[law])
    rng = np.random.default_rng(seed)
    spacing = 2 * A * 0.995
    g = np.arange(side) * spacing
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x = x + rng.normal(0.0, 0.002 * A, x.shape)
    L = side * spacing
    v = rng.normal(0.0, 0.01, x.shape)
    r = A * (1 + 0.05 * rng.uniform(-1, 1, len(x)))
    mass = RHO * 4 / 3 * np.pi * r**3
    dt = p.recommended_dt(RHO * 4 / 3 * np.pi * (0.95 * A) ** 3 / 2)
    omega = rng.normal(0.0, 0.01 / A, x.shape) if p.tangential else None
    return ReferenceEngine(x, v, r, mass, p, dt, box=[L, L, L], omega=omega)


def measure(side, steps, law):
    eng = packing(side, law)
    eng.setup()
    eng.nevaluations = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        eng.step()
    t = time.perf_counter() - t0
    return len(eng.x), eng.nevaluations / steps, t / steps, eng.nevaluations / t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 22, 46])
    ap.add_argument("--profile", action="store_true", help="cProfile one run at the middle size")
    args = ap.parse_args(argv)
    print(f"{'grains':>8} {'law':>22} {'evaluations/step':>17} {'ms/step':>9} {'evaluations/s':>14}")
    for side in args.sizes:
        for law in LAWS:
            n, per_step, t, rate = measure(side, args.steps, law)
            print(f"{n:8d} {law:>22} {per_step:17.0f} {1e3 * t:9.2f} {rate:14.3g}")
    if args.profile:
        side = args.sizes[len(args.sizes) // 2]
        eng = packing(side)
        eng.setup()
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(args.steps):
            eng.step()
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
