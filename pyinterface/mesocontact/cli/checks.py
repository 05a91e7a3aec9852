"""``mesocontact crosscheck | convergence``: the engines checked against each other.

Thin command-line layer over :mod:`mesocontact.scenes.crosschecks.crosscheck` (LAMMPS against
the reference engine, step by step) and :mod:`mesocontact.scenes.crosschecks.convergence`
(accuracy against time step and run time; its plot is
:mod:`mesocontact.plots.convergence`). ``crosscheck`` exits 1 when a check fails.
"""

from __future__ import annotations

import argparse
import sys
import time

from ..scenes.crosschecks import convergence, crosscheck
from .common import (add_threads_option, count, emit_json, guarded, nonnegative_int,
                     nonnegative_number, positive_number, writable_dir, writable_file)


def register(subparsers) -> None:
    """Add crosscheck and convergence to the ``mesocontact`` parser."""
    _register_crosscheck(subparsers)
    _register_convergence(subparsers)


# ------------------------------------------------------------ crosscheck
def _crosscheck_main(args) -> int:
    if args.scene == "mesh":
        return _mesh_crosscheck_main(args)
    kw = dict(friction=True) if args.friction else {}
    if args.rolling:
        kw["rolling"] = True
    if args.scene == "packing":
        kw.update(agitation=args.agitation, unloading=args.unloading)
    elif args.scene == "box":
        kw.update(agitation=args.agitation, unloading=args.unloading, adhesion=args.adhesion)
    else:
        kw.update(chi=args.chi, adhesion=args.adhesion, frozen=args.frozen,
                  unloading=args.unloading)
        if args.radius2 is not None:
            kw["radius2"] = args.radius2
    kw["dt_factor"] = args.dt_factor
    if args.keep:
        writable_dir("--keep", args.keep)
    rep = crosscheck.crosscheck(args.scene, n=args.n, steps=args.steps, seed=args.seed,
                                tol=args.tol, tol_free=args.tol_free, keep=args.keep,
                                threads=args.threads, **kw)
    print(crosscheck.format_report(rep))
    if args.json:
        emit_json(rep.to_dict())
    return 0 if rep.passed else 1


def _mesh_crosscheck_main(args) -> int:
    from ..scenes.crosschecks import crosscheck_mesh
    if args.keep:
        writable_dir("--keep", args.keep)
    # the mesh scene's own bound (1e-12) unless --tol was given
    tol = 1e-12 if args.tol == crosscheck.DEFAULT_TOL else args.tol
    rep = crosscheck_mesh.mesh_crosscheck(n=args.n or 12, steps=args.steps or 1500,
                                          seed=args.seed, tol=tol, keep=args.keep,
                                          threads=args.threads)
    print(crosscheck_mesh.format_mesh_report(rep))
    if args.json:
        emit_json(rep.to_dict())
    return 0 if rep.passed else 1


def _register_crosscheck(subparsers) -> None:
    p = subparsers.add_parser(
        "crosscheck", help="LAMMPS against the reference engine, synchronised and free-running",
        description=crosscheck.__doc__.split("\n\n")[0] + " Prints a table; the last line is "
        "'max relative force difference: X' (or one JSON object with --json). Exits non-zero "
        "when a check fails.")
    add_threads_option(p, serial=True)
    p.add_argument("--scene", choices=crosscheck.SCENES + ("mesh",), default="packing",
                   help="packing (periodic, two species), impact (two grains head-on), box "
                        "(grains between plane walls, fix wall/gran/luding, under a moving "
                        "lid) or mesh (grains in a turning drum of triangles, fix "
                        "wall/gran/luding ... mesh, forces and torques); default packing")
    p.add_argument("--n", type=count, default=None,
                   help="grains in the packing or box (default 300)")
    p.add_argument("--steps", type=count, default=None,
                   help="steps (default 500 packing and box, 300 impact)")
    p.add_argument("--seed", type=nonnegative_int, default=1,
                   help="packing or box seed (default 1)")
    tol, free_steps = crosscheck.DEFAULT_TOL, crosscheck.FREE_STEPS
    p.add_argument("--tol", type=positive_number, default=tol,
                   help=f"mode (a) bound on the max relative force difference (default {tol:g})")
    p.add_argument("--tol-free", type=positive_number, default=None,
                   help=f"mode (b) bound on max |dx|/a_min over the first {free_steps} steps "
                        "(default: the bound implied by --tol)")
    p.add_argument("--dt-factor", type=positive_number, default=1.0,
                   help="dt in units of Params.recommended_dt of the lightest pair (default 1)")
    p.add_argument("--unloading", choices=("linear", "sqrt"), default="linear",
                   help="k2 rule (default linear)")
    p.add_argument("--agitation", type=nonnegative_number, default=2.0,
                   help="packing, box: rms grain speed in units of v_p (default 2)")
    p.add_argument("--friction", action="store_true",
                   help="packing: tangential friction, spinning grains; torques are compared "
                        "too (the box always has friction)")
    p.add_argument("--rolling", action="store_true",
                   help="packing, box: rolling and twisting resistance too (implies --friction; "
                        "for the box, grains and walls); pair/local's rolling and twisting "
                        "torques p11-p14 are compared and each limit must be reached")
    p.add_argument("--chi", type=positive_number, default=2.0,
                   help="impact: approach speed / v_p (default 2)")
    p.add_argument("--adhesion", choices=("reversible", "jumpin", "none"), default="reversible",
                   help="impact: adhesion mode; box: the walls' mode, reversible or jumpin "
                        "(default reversible)")
    p.add_argument("--frozen", action="store_true", help="impact: grain 2 held fixed")
    p.add_argument("--radius2", type=positive_number, default=None,
                   help="impact: radius of grain 2 in m (default 0.8e-3)")
    p.add_argument("--keep", metavar="DIR", default=None, help="keep data file and dumps here")
    p.add_argument("--json", action="store_true", help="print the numbers as one JSON line last")
    p.set_defaults(func=guarded(_crosscheck_main))


# ----------------------------------------------------------- convergence
def _convergence_engines(text):
    """--engines: a comma-separated subset of convergence.ENGINES (ValueError)."""
    engines = tuple(e.strip() for e in text.split(",") if e.strip())
    bad = [e for e in engines if e not in convergence.ENGINES]
    if bad or not engines:
        raise ValueError(f"--engines {text!r} must be a comma-separated list of "
                         f"{', '.join(convergence.ENGINES)}")
    return engines


def _convergence_main(args) -> int:
    names = list(convergence.CASES) if args.case == "all" else [args.case]
    # the sweep starts at dt = t_c/10, so a finer end below it is no sweep
    if not args.max_n >= 10:
        raise ValueError(f"--max-n {args.max_n:g} must be >= 10 (N runs from 10 to --max-n)")
    engines = _convergence_engines(args.engines)
    if args.plot and args.out:
        writable_file("--out", args.out)
    if args.quick:
        ns = convergence.sweep_ns(10, min(args.max_n, 1e3), 4)
    else:
        ns = convergence.sweep_ns(10, args.max_n, args.per_decade)
    results = []
    t0 = time.perf_counter()
    for name in names:
        res = convergence.run_case(name, ns, engines, progress=not args.no_progress)
        results.append(res)
        print(convergence.table(res))
        print()
        sys.stdout.flush()
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
    if args.plot:
        from ..plots.convergence import plot  # noqa: PLC0415 - matplotlib on use

        path = args.out or ("convergence.png" if len(names) == 1 and names[0] == "default"
                            else f"convergence_{args.case}.png")
        print(f"wrote {plot(results, path)}")
    if args.json:
        rows = [{k: r[k] for k in ("engine", "case", "dt_over_tc", "error", "wall_s")}
                for res in results for r in res["rows"]]
        order = {res["case"]: {e: f["p"] for e, f in res["order"].items()} for res in results}
        fits = {res["case"]: dict(res["order"], expected=convergence.CASES[res["case"]].order)
                for res in results}
        if len(results) == 1:
            order, fits = order[results[0]["case"]], fits[results[0]["case"]]
        emit_json({"rows": rows, "order": order, "fit": fits,
                   "exact": {res["case"]: res["exact"] for res in results},
                   "tc": "t_c(kp) = pi sqrt(mr/kp)"})
    return 0


def _register_convergence(subparsers) -> None:
    cases = convergence.CASES
    p = subparsers.add_parser(
        "convergence", help="error of e against time step and run time, LAMMPS and reference",
        description="Sweep dt = t_c(kp)/N (N log-spaced from 10 to --max-n) for one collision, "
                    "measure |e - e_exact| against the exact event-driven solver and the wall "
                    "time for the LAMMPS and reference engines, and fit the order of "
                    "convergence. Cases: " + "; ".join(
                        f"{c.name}: order {c.order}, {c.why}" for c in cases.values()),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--case", choices=list(cases) + ["all"], default="default")
    p.add_argument("--max-n", type=positive_number, default=1e4,
                   help="finest step dt = t_c(kp)/max_n (>= 10)")
    p.add_argument("--per-decade", type=count, default=8, help="time steps per decade of N")
    p.add_argument("--quick", action="store_true",
                   help="N from 10 to min(max_n, 1000), 4 per decade (seconds, not minutes)")
    p.add_argument("--engines", default=",".join(convergence.ENGINES),
                   help="comma-separated engines")
    p.add_argument("--plot", action="store_true",
                   help="write convergence.png (convergence_<case>.png for other cases)")
    p.add_argument("--out", default=None, help="plot file name")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help='print {"rows": [...], "order": {...}} as the last line')
    p.set_defaults(func=guarded(_convergence_main))
