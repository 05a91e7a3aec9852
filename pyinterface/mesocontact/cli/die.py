"""``mesocontact die``: confined compaction of sticky grains in a cylindrical die.

Thin command-line layer over :mod:`mesocontact.scenes.packings.die` (which builds and
runs the LAMMPS scene) and :func:`mesocontact.plots.packing.plot_die`. Prints
a readable report; ``--plot`` writes a PNG; ``--json`` prints one JSON object
as the last line.
"""

from __future__ import annotations

from .common import DefaultsHelp, guarded, nonnegative_number, positive_number
from .packing import _common, _finish, check_outputs


def _check_speed(cfg):
    """Refuse a piston too fast for the grains (see DieConfig.max_piston_speed)."""
    vmax = cfg.max_piston_speed
    if cfg.piston_speed > vmax:
        raise ValueError(
            f"--speed {cfg.piston_speed:g} m/s is too fast: a grain struck by the piston "
            f"sinks into it by v sqrt(m0/kp), which must stay below 0.05 a0, so --speed "
            f"<= {vmax:.3g} m/s for these grains (faster, LAMMPS loses atoms)")


def cmd_die(args):
    """Pour, load with the piston to the target stress, unload; --plot writes die.png."""
    from ..plots.packing import plot_die  # noqa: PLC0415
    from ..scenes.packings import die  # noqa: PLC0415

    cfg = die.DieConfig(
        n=args.n, bond=args.bond, mu=args.mu, seed=args.seed, beta=args.beta,
        die_radius=args.die_radius, wall_mu=args.wall_mu, target_stress=args.target,
        piston_speed=args.speed, steps_per_tc=args.steps_per_tc)
    _check_speed(cfg)
    check_outputs(args)
    c = cfg
    print(f"die: {c.n} grains, radius {c.radius:g} m (+-{100 * c.polydispersity:g} %), "
          f"poured into a cylinder of radius R = {c.die_radius:g} a = "
          f"{c.cylinder_radius * 1e3:.3g} mm; piston at {c.piston_speed:g} m/s up to "
          f"{c.target_stress:g} Pa and back")
    print(f"pair_coeff * * {c.params.pair_coeff()}")
    print(f"walls (floor, side, piston): {c.wall.pair_coeff()}"
          + ("" if c.wall_mu > 0 else "  (no wall friction)"))
    print(f"Bo = {c.bond:g} (fa = {c.fa:.4g} N), beta = {c.beta:g}, mu = {c.mu:g}; "
          f"dt = {c.dt:.4g} s, {c.sample_steps} steps per sample")
    r = die.die(cfg, progress=not args.quiet, log=args.log, threads=args.threads)
    print(f"LAMMPS ran on {r.threads} thread(s)")
    s = r.summary()
    k = r.peak
    print(f"poured bed: H0 = {r.height0 * 1e3:.3f} mm, solid fraction "
          f"{s['packing_fraction']['start']:.3f}"
          + ("" if r.settled else " (NOT settled: time cap)"))
    print()
    print(f"{'':9} {'strain':>7} {'stress (Pa)':>12} {'F_floor':>10} {'F_piston':>10} "
          f"{'F_side':>10} {'balance':>10} {'KE/PE':>8}")
    step = max(1, r.strain.size // 24)
    show = sorted(set(range(0, r.strain.size, step)) | {k, r.strain.size - 1})
    for i in show:
        branch = "loading" if r.loading[i] else "unloading"
        print(f"{branch:9} {r.strain[i]:7.4f} {r.stress[i]:12.2f} {r.floor_force[i]:10.4g} "
              f"{r.piston_force[i]:10.4g} {r.side_force[i]:10.4g} {r.balance[i]:10.3g} "
              f"{r.ke_ratio[i]:8.2g}")
    print()
    print(f"peak: stress {r.peak_stress:.5g} Pa at strain {r.peak_strain:.4f} "
          f"(solid fraction {s['packing_fraction']['peak']:.3f}); KE/PE = {r.ke_ratio[k]:.2g}")
    print(f"  force balance F_floor + F_piston + F_side + M g = {r.balance[k]:+.3g} N "
          f"({100 * r.balance[k] / (r.piston_force[k] + r.weight):+.2f} % of F_piston + M g; "
          f"the grains' mean acceleration M dv/dt = {r.inertia[k]:+.3g} N)")
    print(f"  contacts on the limit branch (k2 = kp): {100 * r.limit_fraction:.1f} %; "
          f"{r.coordination:.2f} contacts per grain")
    print(f"irreversible strain {r.irreversible_strain:.4f} (bed height after unloading "
          f"{r.height_final * 1e3:.3f} mm); the unloading stress reaches 0 at strain "
          f"{r.release_strain:.4f}")
    print(f"work in {r.work_loading:.4g} J, returned {r.work_unloading:.4g} J "
          f"({100 * (1 - r.work_unloading / r.work_loading):.1f} % dissipated)")
    print(f"after unloading: floor carries {-r.final_floor_force / r.weight:.4f} x the weight"
          + (f", the side wall {-r.final_side_force / r.weight:.4f}" if c.wall_mu > 0 else ""))
    print(f"wall time {r.wall_time:.1f} s ({r.steps} steps)")
    return _finish(args, s, plot_die, r)


def register(subparsers):
    """Add die to the ``mesocontact`` parser."""
    from ..scenes.packings.die import DieConfig  # noqa: PLC0415

    dc = DieConfig()
    p = subparsers.add_parser(
        "die", formatter_class=DefaultsHelp,
        help="confined compaction of sticky grains in a die; stress-strain loop",
        description="Pours N sticky grains (reference contact, kc = beta k1, reversible "
                    "adhesion fa = Bo m0 g, friction mu) under gravity into a cylindrical "
                    "die (fix wall/gran/luding zcylinder and a floor), then drives a piston "
                    "down at constant speed until its stress reaches TARGET and back up "
                    "until it loses contact; reports the stress-strain loop, the "
                    "irreversible strain, the contacts on the limit branch at the peak and "
                    "the force balance floor + piston + side wall + weight. The walls have "
                    "the grains' law without adhesion; --wall-mu adds wall friction. "
                    "--plot writes die.png. The default (N = 300) takes about 17 s.")
    p.set_defaults(n=dc.n, beta=dc.beta)
    p.add_argument("--bond", type=nonnegative_number, default=dc.bond, metavar="BO",
                   help="adhesion fa = BO m0 g")
    p.add_argument("--mu", type=nonnegative_number, default=dc.mu,
                   help="grain-grain Coulomb friction")
    p.add_argument("--wall-mu", type=nonnegative_number, default=dc.wall_mu, metavar="MU",
                   help="friction of floor, side wall and piston; 0 = none")
    p.add_argument("--die-radius", type=positive_number, default=dc.die_radius, metavar="R",
                   help="die radius in mean grain radii")
    p.add_argument("--target", type=positive_number, default=dc.target_stress, metavar="PA",
                   help="piston stress at which unloading starts, Pa")
    p.add_argument("--speed", type=positive_number, default=dc.piston_speed, metavar="V",
                   help=f"piston speed, m/s; at most 0.05 a0 sqrt(kp/m0) = "
                        f"{dc.max_piston_speed:.3g} m/s for these grains (the "
                        "overlap v sqrt(m0/kp) of a grain struck by the piston stays "
                        "below 0.05 a0)")
    _common(p, "die.png")
    p.set_defaults(func=guarded(cmd_die))
