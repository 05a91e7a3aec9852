"""``mesocontact drum``: the dynamic angle of repose of sticky grains in a rotating drum
of triangles (fix wall/gran/luding ... mesh ... move rotate).

Thin command-line layer over :mod:`mesocontact.scenes.packings.drum` and
:func:`mesocontact.plots.drum.plot_drum`.
"""

from __future__ import annotations

from .common import (DefaultsHelp, add_jobs_option, announce_jobs, guarded, nonnegative_number,
                     positive_number)
from .packing import _common, _finish, check_outputs


def cmd_drum(args):
    """One drum per Bond number; a table; --plot writes drum.png."""
    from ..plots.drum import plot_drum  # noqa: PLC0415
    from ..scenes.packings import drum  # noqa: PLC0415

    cfg = drum.DrumConfig(n=args.n, seed=args.seed, beta=args.beta, mu=args.mu,
                          period=args.period, spin_up=args.spin_up, measure=args.measure,
                          steps_per_tc=args.steps_per_tc)
    check_outputs(args)
    c = cfg
    print(f"drum: {c.n} grains (radius {c.radius:g} m +-{100 * c.polydispersity:g} %), drum "
          f"R = {c.drum_radius:g} a, L = {c.drum_length:g} a, {c.facets} facets, {c.lifters} "
          f"lifters, {len(c.triangles())} triangles; period {c.period:g} s (Fr = "
          f"{c.froude:.3g}); mu = {c.mu:g}, dt = {c.dt:.4g} s")
    jobs = announce_jobs(args, len(args.bond), cfg.n, "drum") if len(args.bond) > 1 else 1
    print(f"{'Bo':>6} {'angle (deg)':>12} {'+-':>6} {'torque balance':>15} {'contacts':>9} "
          f"{'time (s)':>9}")

    def report(k, r):
        s = r.summary()
        angle = "carried" if s["carried"] else f"{s['angle_deg']:.2f}"
        print(f"{args.bond[k]:6g} {angle:>12} {s['angle_std_deg']:6.2f} "
              f"{s['torque_balance']:15.3g} {s['contacts']:9.1f} {s['wall_time']:9.1f}",
              flush=True)

    results = drum.drum_sweep(args.bond, cfg, progress=not args.quiet, log=args.log,
                              threads=args.threads, jobs=jobs, report=report)
    if results:
        print(f"LAMMPS ran on {results[0].threads} thread(s)")
    summary = dict(runs=[r.summary() for r in results])
    return _finish(args, summary, plot_drum, results)


def register(subparsers):
    """Add drum to the ``mesocontact`` parser."""
    from ..scenes.packings.drum import DrumConfig  # noqa: PLC0415

    dc = DrumConfig()
    p = subparsers.add_parser(
        "drum", formatter_class=DefaultsHelp,
        help="rotating drum of triangles: dynamic angle of repose against the Bond number",
        description="Fills a closed drum with lifters (an STL mesh, fix wall/gran/luding ... "
                    "mesh ... move rotate) partly with N frictional grains, sticky at Bond "
                    "number Bo (reversible adhesion fa = Bo m0 g, also to the drum), turns it "
                    "and measures the dynamic angle of repose (the azimuth of the bed's "
                    "centre of mass) after a spin-up, and the balance of the drum's torque "
                    "against the bed's weight. --plot writes drum.png.")
    p.set_defaults(n=dc.n, beta=dc.beta)
    p.add_argument("--bond", type=nonnegative_number, nargs="+", default=[0.0], metavar="BO",
                   help="one run per Bond number")
    p.add_argument("--mu", type=nonnegative_number, default=dc.mu, help="Coulomb friction")
    p.add_argument("--period", type=positive_number, default=dc.period, help="s per turn")
    p.add_argument("--spin-up", type=positive_number, default=dc.spin_up,
                   help="turns before measuring")
    p.add_argument("--measure", type=positive_number, default=dc.measure,
                   help="turns measured")
    add_jobs_option(p, "drums")
    _common(p, "drum.png")
    p.set_defaults(func=guarded(cmd_drum))
