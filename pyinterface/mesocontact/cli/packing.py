"""``mesocontact pack | compact``: many-grain scenes (the die: :mod:`mesocontact.cli.die`).

Thin command-line layer over :mod:`mesocontact.scenes.packings.packing` and
:mod:`mesocontact.scenes.packings.compaction` (which build and run the LAMMPS scenes) and
:mod:`mesocontact.plots.packing` (the plots). Each
subcommand prints a readable report; ``--plot`` writes a PNG; ``--json``
prints one JSON object as the last line.
"""

from __future__ import annotations

import math
from dataclasses import replace

from .common import (DefaultsHelp, add_jobs_option, add_threads_option, announce_jobs, count,
                     emit_json, figure_path, guarded, nonnegative_number, positive_number,
                     writable_file)


def check_outputs(args):
    """Before the simulation: refuse a --log or a figure location (with --plot)
    that cannot be written, instead of failing after the run."""
    if args.log is not None:
        writable_file("--log", args.log)
    if args.plot:
        figure_path(args)


def _finish(args, summary, plot, result):
    """The end of a subcommand: with --plot write the figure (its path goes into the
    summary), with --json print the summary as the last line; exit code 0."""
    if args.plot:
        path = plot(result, figure_path(args))
        print(f"wrote {path}")
        summary["figure"] = path
    if args.json:
        emit_json(summary)
    return 0


def _common(p, output, seed_help="random seed (positions, radii)", **seed_kw):
    p.add_argument("--n", type=count, default=p.get_default("n"), help="number of grains")
    p.add_argument("--seed", type=count, default=1, help=seed_help, **seed_kw)
    p.add_argument("--beta", type=nonnegative_number, default=p.get_default("beta"),
                   help="contact adhesion kc = beta k1")
    p.add_argument("--steps-per-tc", type=positive_number, default=50.0, metavar="N",
                   help="dt = t_c/N, t_c of the stiffest branch (kp), lightest pair")
    p.add_argument("--plot", action="store_true", help=f"write {output}")
    p.add_argument("--output", default=output, help="figure file name (with --plot)")
    p.add_argument("--outdir", default=".", help="directory for the figure")
    p.add_argument("--log", default=None, help="LAMMPS log file (default: none)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object with the results as the last line")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_threads_option(p)


# ------------------------------------------------------------------ pack
_PACK_PNG, _SWEEP_PNG = "pack.png", "pack_sweep.png"

def cmd_pack(args):
    """Pour, settle and measure a bed; --plot writes pack.png. Several Bond numbers,
    rolling coefficients or seeds: every combination, a table, --plot writes the
    sweep figure instead."""
    from ..plots.packing import plot_pack  # noqa: PLC0415
    from ..scenes.packings import packing  # noqa: PLC0415

    cfg = packing.PackConfig(
        n=args.n, bond=args.bond[0], mu=args.mu, seed=args.seed[0], beta=args.beta,
        floor_cells=args.floor, drag_speed=args.drag_speed or None, ke_tol=args.ke_tol,
        max_time=args.max_time, steps_per_tc=args.steps_per_tc, box=args.box,
        side_mu=args.side_mu, rolling=args.rolling[0], twisting=args.twisting)
    sweep = len(args.bond) * len(args.rolling) * len(args.seed) > 1
    if sweep and args.output == _PACK_PNG:
        args.output = _SWEEP_PNG
    check_outputs(args)
    if sweep:
        return _pack_sweep(args, cfg)
    c = cfg
    where = (f"into a box with flat walls ({c.width * 1e3:.2f} mm = {c.floor_cells} d wide, "
             "non-periodic)" if c.box else
             f"onto a rough floor of {c.floor_cells}x{c.floor_cells} frozen grains "
             f"(periodic x, y; box {c.width * 1e3:.2f} mm wide)")
    print(f"pour: {c.n} grains, radius {c.radius:g} m (+-{100 * c.polydispersity:g} %), density "
          f"{c.density:g} kg/m^3, {where}")
    print(f"pair_coeff * * {c.params.pair_coeff()}")
    if c.box:
        print(f"floor:      fix wall/gran/luding {c.floor_params.pair_coeff()} zplane 0 NULL")
        print(f"side walls: fix wall/gran/luding {c.side_params.pair_coeff()} xplane|yplane "
              f"0 {c.width:g}")
    _print_resistance(c)
    adh = f"fa = {c.fa:.4g} N, kca = {c.kca:.4g} N/m (range {c.adhesion_range:g} a)" \
        if c.bond > 0 else "no adhesion"
    drag = f"drag: terminal speed {c.drag_speed:g} m/s" if c.drag_speed else "no drag (free fall)"
    print(f"Bo = {c.bond:g} ({adh}); mu = {c.mu:g}; {drag}; dt = {c.dt:.4g} s")
    r = packing.pack(cfg, progress=not args.quiet, log=args.log, threads=args.threads)
    print(f"LAMMPS ran on {r.threads} thread(s)")
    s = r.summary()
    d0 = 2 * c.radius
    print(f"{'settled' if r.settled else 'NOT settled (time cap)'} after {r.sim_time:.3f} s "
          f"({r.steps} steps): KE per grain = {r.ke_ratio:.2e} m0 g d0")
    window = (f", {s['window_d'][0]:.0f} .. {s['window_d'][1]:.0f} d in x and y"
              if c.box else "")
    print(f"bed height {s['bed_height_d']:.2f} d; slab {s['slab_d'][0]:.2f} .. "
          f"{s['slab_d'][1]:.2f} d above the floor{window} ({r.n_slab} grains)")
    print(f"packing fraction  {r.packing_fraction:.4f}")
    print(f"coordination      {r.coordination:.3f} (rattlers excluded; "
          f"{r.coordination_all:.3f} with them; rattlers {100 * r.rattler_fraction:.1f} %)")
    if c.box:
        wl = r.walls
        print(f"floor force {-wl.floor[2]:.6g} N = {wl.floor_ratio:.5f} x weight M g = "
              f"{wl.weight:.6g} N (average over {1e3 * wl.window:.3g} ms at rest; grains' "
              f"mean acceleration accounts for {wl.inertia:+.2g} N)")
        print(f"side walls carry {0.0 - wl.side_z:.4g} N vertically (friction side_mu = "
              f"{c.side_mu:g}); {wl.floor_contacts:.0f} grains touch the floor")
    else:
        print(f"floor grains moved at most {r.floor_displacement / d0:.2e} d")
    print(f"wall time {r.wall_time:.1f} s")
    return _finish(args, s, plot_pack, r)


def _print_resistance(c):
    if c.rolling > 0 or c.twisting > 0:
        on = " and ".join(f"{name} = {v:g}" for name, v in
                          (("rolling mu_r", c.rolling), ("twisting mu_o", c.twisting)) if v > 0)
        print(f"{on}: kr = ko = kt = {c.resistance_stiffness:.4g} N/m, gamma_r = gamma_o = "
              f"{c.resistance_damping:.4g} kg/s (critical for two mean grains, "
              f"m_rot = I/(2 a'^2) = {c.resistance_mass:.4g} kg)")


def _pack_sweep(args, cfg):
    """mesocontact pack with several --bond, --rolling or --seed values."""
    from ..plots.packing import plot_pack_sweep  # noqa: PLC0415
    from ..scenes.packings.packing_sweep import pack_sweep  # noqa: PLC0415

    total = len(args.bond) * len(args.rolling) * len(args.seed)
    print(f"pour {total} beds of {cfg.n} grains onto a rough floor of {cfg.floor_cells}x"
          f"{cfg.floor_cells} frozen grains{' (box)' if cfg.box else ''}: Bo = "
          f"{', '.join(f'{b:g}' for b in args.bond)}; rolling mu_r = "
          f"{', '.join(f'{r:g}' for r in args.rolling)}; seeds "
          f"{', '.join(str(s) for s in args.seed)}; mu = {cfg.mu:g}")
    if any(r > 0 for r in args.rolling) or cfg.twisting > 0:
        _print_resistance(replace(cfg, rolling=max(args.rolling)))
    jobs = announce_jobs(args, total, cfg.n, "bed")
    print(f"{'mu_r':>5} {'Bo':>6} {'seed':>4} {'phi':>7} {'Z':>6} {'slab':>5} {'wall s':>7}")

    def report(k, n, r):
        c = r.config
        print(f"{c.rolling:5g} {c.bond:6g} {c.seed:4d} {r.packing_fraction:7.4f} "
              f"{r.coordination:6.3f} {r.n_slab:5d} {r.wall_time:7.1f}"
              f"{'' if r.settled else '  NOT settled (time cap)'}", flush=True)

    sweep = pack_sweep(args.bond, args.rolling, args.seed, cfg, progress=report, log=args.log,
                       threads=args.threads, jobs=jobs)
    print()
    print(f"mean over {sweep.seeds.size} seed(s) +- seed-to-seed standard deviation")
    print(f"{'mu_r':>5} {'Bo':>6} {'phi':>16} {'Z':>14}")
    for i, mu_r in enumerate(sweep.rollings):
        for j, bo in enumerate(sweep.bonds):
            print(f"{mu_r:5g} {bo:6g} {sweep.phi_mean[i, j]:8.4f} +- {sweep.phi_std[i, j]:.4f} "
                  f"{sweep.z_mean[i, j]:6.3f} +- {sweep.z_std[i, j]:.3f}")
    print(f"wall time {sweep.wall_time:.1f} s")
    return _finish(args, sweep.summary(), plot_pack_sweep, sweep)


# ---------------------------------------------------------------- compact
def cmd_compact(args):
    """Compress and unload a sticky packing; --plot writes compaction.png."""
    from ..plots.packing import plot_compaction  # noqa: PLC0415
    from ..scenes.packings import compaction  # noqa: PLC0415

    cfg = compaction.CompactConfig(
        n=args.n, bond=args.bond, mu=args.mu, seed=args.seed, beta=args.beta,
        phi_start=args.phi_start, phi_max=args.phi_max, dphi=args.dphi,
        relax_time=args.relax_time, deform_time=args.deform_time,
        steps_per_tc=args.steps_per_tc)
    check_outputs(args)
    c = cfg
    print(f"compaction: {c.n} grains in a periodic box, no gravity, "
          f"{'mu = %g' % c.mu if c.mu > 0 else 'frictionless'}; phi {c.phi_start:g} -> "
          f"{c.phi_max:g} -> {c.phi_start:g} in steps of {c.dphi:g}")
    print(f"pair_coeff * * {c.params.pair_coeff()}")
    print(f"Bo = {c.bond:g} (fa = {c.fa:.4g} N), beta = {c.beta:g}; dt = {c.dt:.4g} s")
    r = compaction.compact(cfg, progress=not args.quiet, log=args.log, threads=args.threads)
    print(f"LAMMPS ran on {r.threads} thread(s)")
    print()
    print(f"{'':9} {'phi':>7} {'P (Pa)':>11} {'Z':>6} {'limit':>6} {'k_eff (N/m)':>12}")
    for k in range(r.phi.size):
        branch = "loading" if r.loading[k] else "unloading"
        keff = r.k_eff[k]
        print(f"{branch:9} {r.phi[k]:7.4f} {r.pressure[k]:11.2f} {r.coordination[k]:6.2f} "
              f"{r.limit_fraction[k]:6.3f} {keff:12.1f}" if math.isfinite(keff) else
              f"{branch:9} {r.phi[k]:7.4f} {r.pressure[k]:11.2f} {r.coordination[k]:6.2f} "
              f"{r.limit_fraction[k]:6.3f} {'-':>12}")
    print()
    print(f"loading pressure rises through {r.p_tol:.3g} Pa (1 % of the peak) at   "
          f"phi = {r.phi_onset:.4f}")
    print(f"unloading pressure falls through it at                        "
          f"phi = {r.phi_residual:.4f}  (irreversible compaction)")
    print(f"unloading pressure falls through 0 (then held in tension) at  "
          f"phi = {r.phi_zero:.4f}")
    print(f"limit branch (dmax >= delta_p): {100 * r.limit_fraction[r.loading][-1]:.1f} % of "
          f"contacts at phi = {r.phi[r.loading][-1]:.3f}")
    print(f"wall time {r.wall_time:.1f} s ({r.steps} steps)")
    s = r.summary()
    return _finish(args, s, plot_compaction, r)


# -------------------------------------------------------------- register
def register(subparsers):
    """Add pack and compact to the ``mesocontact`` parser."""
    from ..scenes.packings.compaction import CompactConfig  # noqa: PLC0415
    from ..scenes.packings.packing import PackConfig  # noqa: PLC0415

    fmt = DefaultsHelp
    pk = PackConfig()
    p = subparsers.add_parser(
        "pack", formatter_class=fmt,
        help="pour grains onto a rough floor (or into a box); packing fraction, coordination",
        description="Pours N grains (radius 1.1 mm +- 10 %, 2000 kg/m^3, k1 = 100, kp = 500 "
                    "N/m, phi_f = 0.05, gamma_n = 0.01 kg/s, friction kt = 2/7 k1) under "
                    "gravity, through a drag that caps the falling speed (gentle "
                    "deposition), onto a frozen rough floor, periodic in x and y; settles "
                    "until the kinetic energy per grain is below KE_TOL m0 g d0; reports "
                    "the packing fraction in a slab 2 d above the floor and 2 d below the "
                    "free surface, and the contacts per grain there. Adhesion as a Bond "
                    "number Bo = fa/(m0 g), reversible, range fa/kca = 0.05 a. "
                    "--box pours into a box with flat walls (fix wall/gran/luding, the "
                    "grains' law) instead, measures 2 d away from the side walls too and "
                    "reports the wall forces (the floor carries the weight). "
                    "--rolling adds rolling resistance (docs/model.md sec. 12), which "
                    "loosens the beds further. Several values of --bond, --rolling or "
                    "--seed pour one bed for each combination, print a table (mean and "
                    "seed-to-seed spread) and with --plot draw phi and Z against Bo "
                    "(pack_sweep.png). The default (N = 400) takes about 10-20 s per bed, "
                    "about twice that with rolling resistance (its damping time, shorter "
                    "than t_c(kp), then sets t_c for --steps-per-tc).")
    p.set_defaults(n=pk.n, beta=pk.beta)
    p.add_argument("--bond", type=nonnegative_number, nargs="+", default=[0.0], metavar="BO",
                   help="Bond number fa/(m0 g); 0 = dry (several: one bed each)")
    p.add_argument("--mu", type=nonnegative_number, default=pk.mu,
                   help="Coulomb friction coefficient")
    p.add_argument("--rolling", type=nonnegative_number, nargs="+", default=[pk.rolling],
                   metavar="MU_R",
                   help="rolling resistance mu_r (pair_coeff ... rolling kr mu_r gamma_r, "
                        "kr = kt, gamma_r critical; needs mu > 0); 0 = none (several: one "
                        "bed each)")
    p.add_argument("--twisting", type=nonnegative_number, default=pk.twisting, metavar="MU_O",
                   help="twisting resistance mu_o (ko = kt, gamma_o critical); 0 = none")
    add_jobs_option(p, "beds")
    p.add_argument("--floor", type=count, default=pk.floor_cells, metavar="CELLS",
                   help="box width CELLS x 2a (rough floor: CELLS floor grains per side)")
    p.add_argument("--box", action="store_true",
                   help="pour into a box with flat walls (floor and four side walls)")
    p.add_argument("--side-mu", type=nonnegative_number, default=pk.side_mu, metavar="MU",
                   help="friction of the box's side walls (with --box; 0: they carry no "
                        "weight)")
    p.add_argument("--drag-speed", type=nonnegative_number, default=pk.drag_speed, metavar="V_T",
                   help="terminal falling speed set by the drag (fix viscous), m/s; "
                        "0 = no drag (free fall)")
    p.add_argument("--ke-tol", type=positive_number, default=pk.ke_tol,
                   help="settled when KE per grain < KE_TOL m0 g d0")
    p.add_argument("--max-time", type=positive_number, default=None,
                   help="time cap of the settling, s (default: the larger of 1 s and three "
                        "times the landing time of the column)")
    _common(p, _PACK_PNG, seed_help="random seed (positions, radii); several: one bed each",
            nargs="+")
    p.set_defaults(func=guarded(cmd_pack), seed=[1])

    cc = CompactConfig()
    p = subparsers.add_parser(
        "compact", formatter_class=fmt,
        help="compress and unload a sticky packing; pressure vs volume fraction",
        description="Compresses N sticky grains (reference contact, kc = beta k1, reversible "
                    "adhesion fa = Bo m0 g) in a periodic box, no gravity, frictionless by "
                    "default, in volume steps (fix deform, then relaxation at constant "
                    "volume) up to PHI_MAX and back; records the virial pressure, the "
                    "contacts per grain and the fraction of contacts on the limit branch "
                    "(dmax >= delta_p, eq. 11). --plot writes compaction.png. The default "
                    "(N = 400, dphi = 0.01) takes about 10-20 s.")
    p.set_defaults(n=cc.n, beta=cc.beta)
    p.add_argument("--bond", type=nonnegative_number, default=cc.bond, metavar="BO",
                   help="adhesion fa = BO m0 g (no gravity acts: BO is fa in grain weights)")
    p.add_argument("--mu", type=nonnegative_number, default=cc.mu,
                   help="Coulomb friction; 0 = none")
    p.add_argument("--phi-start", type=positive_number, default=cc.phi_start,
                   help="first (and last) volume fraction")
    p.add_argument("--phi-max", type=positive_number, default=cc.phi_max, help="largest volume fraction")
    p.add_argument("--dphi", type=positive_number, default=cc.dphi, help="volume fraction step")
    p.add_argument("--deform-time", type=positive_number, default=cc.deform_time,
                   help="time of each compression step, s")
    p.add_argument("--relax-time", type=positive_number, default=cc.relax_time,
                   help="relaxation at constant volume after each step, s")
    _common(p, "compaction.png")
    p.set_defaults(func=guarded(cmd_compact))
