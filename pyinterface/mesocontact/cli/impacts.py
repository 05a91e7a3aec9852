"""``mesocontact demo | impact | sweep | figures | substrate``: two-grain impacts.

Thin command-line layer: argument parsing, printing and file names. The work
is done by :mod:`mesocontact.scenes.collisions.sweeps` (impacts, returning arrays),
:mod:`~mesocontact.scenes.collisions.paper` and :mod:`~mesocontact.scenes.collisions.substrate`, the
drawing by :mod:`mesocontact.plots.impacts`. Every subcommand prints a readable
report, writes its PNG figures into the working directory (or ``--outdir``)
and prints their paths; with ``--json`` the last line of output is one JSON
object with the numbers.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .common import (DefaultsHelp, adhesion_values, count, emit_json, figure_path, guarded,
                     increasing_range, positive_number)
from ..scenes.collisions.impacts import ENGINES

ENGINE_HELP = ("lammps: pair_style gran/luding; reference: the NumPy engine replicating "
               "LAMMPS; exact: the event-driven exact solver (no time step)")


# ------------------------------------------------------------- arguments
def _add_params(p):
    """k1 kp kc phi_f (optional positionals, default the reference set) and the keywords."""
    g = p.add_argument_group("contact parameters (pair_coeff I J k1 kp kc phi_f ...)")
    g.add_argument("k1", nargs="?", type=float, default=100.0,
                   help="plastic loading stiffness, N/m")
    g.add_argument("kp", nargs="?", type=float, default=500.0,
                   help="limit elastic stiffness, N/m")
    g.add_argument("kc", nargs="?", type=float, default=100.0,
                   help="tensile (adhesive) stiffness, N/m")
    g.add_argument("phi_f", nargs="?", type=float, default=0.05,
                   help="plasticity depth, 0 < phi_f <= 1")
    g.add_argument("--damping", type=float, default=0.0, metavar="GAMMA_N",
                   help="linear normal viscous damping, kg/s")
    g.add_argument("--unloading", choices=("linear", "sqrt"), default="linear",
                   help="k2 interpolation: eq. 10 (linear) or eq. 42 (sqrt)")
    g.add_argument("--adhesion", nargs=3, metavar=("MODE", "FA", "KCA"), default=None,
                   help="non-contact adhesion: MODE reversible|jumpin, force FA (N), "
                        "stiffness KCA (N/m); KCA 'kc' means kca = kc")


#: what --wall means, for every subcommand that has it
WALL = ("a plane of infinite mass and radius, LAMMPS fix wall/gran/luding with the same "
        "coefficients (docs/model.md sec. 11: mr = m1, a12 = 2 a1, so chi = v_i / v_p(m1, 2 a1))")


def _add_grains(p, frozen=True):
    g = p.add_argument_group("grains")
    g.add_argument("--radius", type=positive_number, default=1.1e-3, help="radius of grain 1, m")
    g.add_argument("--density", type=positive_number, default=2000.0, help="density of grain 1, kg/m^3")
    g.add_argument("--radius2", type=positive_number, default=None, help="radius of grain 2 (default: grain 1)")
    g.add_argument("--density2", type=positive_number, default=None, help="density of grain 2 (default: grain 1)")
    if frozen:
        g.add_argument("--frozen", action="store_true",
                       help="hold grain 2 fixed (a substrate grain): mr = m1")
    g.add_argument("--wall", action="store_true",
                   help=f"grain 1 hits a flat wall instead of grain 2: {WALL}; not with "
                        "--radius2, --density2, --frozen")


#: what the time-step options are checked against, for their help
STEP_CHECK = ("checked: above 1/20 of the shortest contact time a warning, at or beyond the "
              "stability limit of velocity Verlet (2 sqrt(mr/kp) undamped) an error; "
              "docs/model.md sec. 14")


def _add_step(p, default_note="t_c(kp)/100"):
    g = p.add_mutually_exclusive_group()
    g.add_argument("--dt", type=positive_number, default=None,
                   help=f"time step, s ({STEP_CHECK})")
    g.add_argument("--steps-per-tc", type=positive_number, default=None, metavar="N",
                   help=f"time step dt = t_c(kp)/N (default {default_note}; undamped, N < 20 "
                        "warns and N <= pi/2 is refused)")


def _add_common(p):
    p.add_argument("--json", action="store_true",
                   help="print one JSON object with the results as the last line")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def _params(args):
    from ..params import Params  # noqa: PLC0415

    kw = dict(k1=args.k1, kp=args.kp, kc=args.kc, phi_f=args.phi_f, damping=args.damping,
              unloading=args.unloading)
    if args.adhesion is not None:
        mode, fa, kca = args.adhesion
        if mode == "none":
            raise ValueError("--adhesion none takes no FA KCA; leave --adhesion out")
        fa, kca = adhesion_values(fa, kca)
        kw.update(adhesion=mode, fa=fa, kca=kca)
    return Params(**kw)


def _grains(args):
    from ..scenes.collisions.sweeps import Grains  # noqa: PLC0415

    return Grains(args.radius, args.density, args.radius2, args.density2,
                  getattr(args, "frozen", False), getattr(args, "wall", False))


def _describe(g):
    """One line naming what collides, with mr and a12."""
    if g.wall:
        what = f"grain a = {g.radius:g} m on a plane wall"
    else:
        what = f"grains: a1 = {g.radius:g} m, a2 = {g.r2:g} m{' (frozen)' if g.frozen else ''}"
    return f"{what}, mr = {g.mr:.6g} kg, a12 = {g.a12:.6g} m"


def _fmt(x, spec=".6f"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


# ------------------------------------------------------------------ demo
def cmd_demo(args):
    """Reference-set impacts across chi in LAMMPS vs eqs. 27/28 -> restitution.png."""
    from ..plots.impacts import plot_restitution  # noqa: PLC0415
    from ..scenes.collisions import sweeps  # noqa: PLC0415

    increasing_range(args.chi_min, args.chi_max, "--chi-min, --chi-max")
    figure_path(args)
    t0 = time.perf_counter()
    d = sweeps.demo(args.points, steps_per_tc=args.steps_per_tc, engine=args.engine,
                    progress=not args.quiet, lo=args.chi_min, hi=args.chi_max)
    p = d["params"]
    c1, c2 = d["window"]
    print(f"Two-grain impacts, reference set: k1 = {p.k1:g} N/m, kp = {p.kp:g} N/m, "
          f"kc = {p.kc:g} N/m, phi_f = {p.phi_f:g} (eta = {p.eta:g}, beta = {p.beta:g}),")
    # the exact engine is event-driven: no time step to report
    step = f", dt = t_c(kp)/{d['steps_per_tc']:g} = {d['dt']:.4g} s" if d["dt"] else ""
    print(f"radius {d['grains'].radius:g} m, density {d['grains'].density:g} kg/m^3; "
          f"engine {d['engine']}{step}")
    print(f"sticking window (eqs. 31, 35): chi_c1 = {c1:.4f}, chi_c2 = {c2:.4f}")
    print()
    print(f"{'chi':>10} {'e ' + d['engine']:>14} {'e theory':>12} {'difference':>12}")
    rows = []
    for chi, e, th, df in zip(d["chi"], d["e"], d["e_theory"], d["diff"]):
        mark = "  (sticks)" if c1 <= chi <= c2 else ""
        print(f"{chi:10.4f} {e:14.6f} {th:12.6f} {df:12.2e}{mark}")
        rows.append(dict(chi=float(chi), e_lammps=float(e), e_theory=float(th), diff=float(df)))
    path = plot_restitution(d, figure_path(args))
    total = time.perf_counter() - t0
    print()
    print(f"max |e - theory| = {d['max_abs_diff']:.2e} over {len(rows)} impacts "
          f"({d['seconds']:.1f} s of impacts, {total:.1f} s in all)")
    print(f"wrote {path}")
    if args.json:
        emit_json(dict(command="demo", engine=d["engine"], steps_per_tc=d["steps_per_tc"],
                       dt=d["dt"], chi_c1=c1, chi_c2=c2, table=rows,
                       max_abs_diff=d["max_abs_diff"], seconds=total, figure=path))
    return 0


# ---------------------------------------------------------------- impact
def cmd_impact(args):
    """One impact with user parameters; --plot writes the loop and the energies."""
    from ..plots.impacts import plot_impact  # noqa: PLC0415
    from ..scenes.collisions import sweeps  # noqa: PLC0415
    from ..scenes.collisions.impacts import impact  # noqa: PLC0415

    p = _params(args)
    g = _grains(args)
    if args.plot:
        figure_path(args)
    if args.chi is not None:
        v = sweeps.velocity_for_chi(p, g, args.chi)
    else:
        v = args.velocity
    dt = None
    if args.engine != "exact":
        dt = sweeps.time_step(p, g, dt=args.dt, steps_per_tc=args.steps_per_tc)
    r = impact(p, velocity=float(v), engine=args.engine, dt=dt, **g.impact_kwargs())
    th = sweeps.theory_sweep(p, g, velocity=[v])
    e_n_th, e_th = float(th["e_n"][0]), float(th["e"][0])
    dp = p.delta_p(g.a12)
    print(f"pair_coeff * * {p.pair_coeff()}")
    print(f"{_describe(g)}; v_p = "
          f"{_fmt(p.v_p(g.mr, g.a12) if not p.elastic else math.nan, '.6g')} m/s")
    print(f"engine {r.engine}" + (f", dt = {r.dt:.4g} s, {r.steps} steps" if r.dt else ""))
    print(f"v_inf = {v:.6g} m/s   chi = {_fmt(r.chi, '.6g')}")
    print(f"e     = {r.e:.6f}   (theory, eq. 16b: {_fmt(e_th)})")
    print(f"e_n   = {r.e_n:.6f}   (theory, eqs. 27-29: {_fmt(e_n_th)})")
    print(f"stuck = {r.stuck}")
    print(f"dmax  = {r.dmax:.6g} m" + (f" ({r.dmax / dp:.4f} delta_p)" if math.isfinite(dp) else ""))
    if p.damping > 0 and not p.elastic:
        print("(closed forms assume no damping: compare with --engine exact)")
    out = dict(command="impact", engine=r.engine, partner=r.partner, mr=g.mr, a12=g.a12,
               dt=r.dt, steps=r.steps, v_inf=v, chi=r.chi, e=r.e, e_n=r.e_n,
               stuck=bool(r.stuck), dmax=r.dmax, e_theory=e_th, e_n_theory=e_n_th,
               pair_coeff=p.pair_coeff())
    if args.plot:
        tc1 = math.pi * math.sqrt(g.mr / p.k1)
        lam = sweeps.trajectory(p, g, v, engine=args.engine, dt=dt,
                                duration=args.duration * tc1)
        ex = None if args.engine == "exact" else sweeps.trajectory(
            p, g, v, engine="exact", duration=lam["t"][-1])
        path = plot_impact(lam, figure_path(args), exact=ex, params=p,
                           a12=g.a12, title=f"chi = {_fmt(r.chi, '.4g')}, e = {r.e:.4f}"
                           + (" (grain on a plane wall)" if g.wall else ""))
        print(f"wrote {path}")
        out["figure"] = path
    if args.json:
        emit_json(out)
    return 0


# ----------------------------------------------------------------- sweep
def cmd_sweep(args):
    """Restitution vs chi or velocity for user parameters: lines + engine points."""
    from ..plots.impacts import plot_sweep  # noqa: PLC0415
    from ..scenes.collisions import sweeps  # noqa: PLC0415

    p = _params(args)
    g = _grains(args)
    use_chi = args.velocity is None
    lo, hi = (args.chi if args.chi is not None else (0.05, 10.0)) if use_chi else args.velocity
    increasing_range(lo, hi, "--chi LO HI" if use_chi else "--velocity LO HI")
    figure_path(args)
    xs = np.geomspace(lo, hi, args.points) if args.log else np.linspace(lo, hi, args.points)
    if use_chi and p.elastic:
        raise ValueError("kp == k1 has no v_p, so no chi: use --velocity LO HI")
    kw = dict(chi=xs) if use_chi else dict(velocity=xs)
    s = sweeps.restitution_sweep(p, g, engine=args.engine, dt=args.dt,
                                 steps_per_tc=args.steps_per_tc, progress=not args.quiet, **kw)
    key = "e_n" if use_chi and p.adhesion == "none" else "e"
    th = sweeps.theory_sweep(p, g, **kw)
    dense = np.geomspace(lo, hi, 400) if args.log else np.linspace(lo, hi, 400)
    dkw = dict(chi=dense) if use_chi else dict(velocity=dense)
    lines = []
    thl = sweeps.theory_sweep(p, g, **dkw)
    closed = bool(np.all(np.isfinite(thl[key])))
    if closed:
        lines.append((dense, thl[key], "theory (eqs. 16b, 27-29)" if key == "e"
                      else "theory (eqs. 27-29)", "k-"))
    need_exact = args.exact_line or not closed or p.adhesion != "none"
    ex = None
    if need_exact:
        exl = sweeps.exact_sweep(p, g, progress=not args.quiet, **dkw)
        lines.append((dense, exl[key], "exact solver", "b--"))
        ex = sweeps.exact_sweep(p, g, **kw)[key]
    window = None
    if use_chi and not p.elastic:
        from .. import theory  # noqa: PLC0415

        c1, c2 = theory.sticking_window(p.eta, p.beta, p.unloading)
        window = (c1, c2) if np.isfinite(c1) else None
    # compare with the exact solver whenever the closed forms are inexact (damping,
    # adhesion acting inside the contact), else with the closed forms
    use_exact = ex is not None and (not closed or p.adhesion != "none")
    ref = ex if use_exact else th[key]
    xlabel = r"$\chi = v_i/v_p$" if use_chi else r"$v_i^\infty$ (m/s)"
    path = plot_sweep(dict(x=xs, e=s[key], xlabel=xlabel, ylabel=key, lines=lines,
                           window=window, log=args.log, label=args.engine),
                      figure_path(args), title=f"pair_coeff {p.pair_coeff()}")
    name = "chi" if use_chi else "v_inf"
    refname = "exact" if use_exact else "theory"
    print(f"pair_coeff * * {p.pair_coeff()}; engine {args.engine}"
          + (f", dt = {s['dt']:.4g} s" if s["dt"] else ""))
    print(_describe(g))
    print(f"{name:>12} {key + ' ' + args.engine:>14} {key + ' ' + refname:>14} {'difference':>12} stuck")
    rows = []
    for i, x in enumerate(xs):
        r = float(ref[i]) if ref is not None else math.nan
        print(f"{x:12.6g} {s[key][i]:14.6f} {_fmt(r):>14} {_fmt(s[key][i] - r, '.2e'):>12} "
              f"{bool(s['stuck'][i])}")
        rows.append({name: float(x), key: float(s[key][i]), f"{key}_{refname}": r,
                     "diff": float(s[key][i] - r), "stuck": bool(s["stuck"][i]),
                     "chi": float(s["chi"][i])})
    diffs = [abs(r["diff"]) for r in rows if math.isfinite(r["diff"])]
    if diffs:
        print(f"max |{key} - {refname}| = {max(diffs):.2e}")
    print(f"wrote {path}")
    if args.json:
        emit_json(dict(command="sweep", engine=args.engine, partner=g.partner, mr=g.mr,
                       a12=g.a12, dt=s["dt"], quantity=key,
                       reference=refname, table=rows,
                       max_abs_diff=max(diffs) if diffs else None, figure=path))
    return 0


# --------------------------------------------------------------- figures
def _parse_only(text):
    """--only LIST: figure numbers and ranges A-B, comma-separated; an empty or
    malformed selection is an error naming --only (not zero figures)."""
    from ..scenes.collisions.paper import FIGURES  # noqa: PLC0415

    if text is None:
        return sorted(FIGURES)
    out = []
    for part in filter(None, (x.strip() for x in text.split(","))):
        out += _only_part(text, part)
    if not out:
        raise ValueError(f"--only {text!r} selects no figure: give numbers or ranges A-B "
                         f"(A <= B) among {sorted(FIGURES)}")
    bad = [n for n in out if n not in FIGURES]
    if bad:
        raise ValueError(f"--only {text!r}: figures {bad} are not among {sorted(FIGURES)}")
    return sorted(set(out))


def _only_part(text, part):
    """One item of --only: N or A-B with A <= B."""
    try:
        a, b = (int(x) for x in part.split("-")) if "-" in part else (int(part),) * 2
    except ValueError:
        raise ValueError(f"--only {text!r}: {part!r} is not a figure number N or a "
                         "range A-B") from None
    if a > b:
        raise ValueError(f"--only {text!r}: range {part!r} is reversed (A-B needs A <= B)")
    return list(range(a, b + 1))


def cmd_figures(args):
    """The paper's figures 5-16, one PNG each (figN.png)."""
    from ..plots.impacts import PLOTS  # noqa: PLC0415
    from ..scenes.collisions import paper  # noqa: PLC0415

    nums = _parse_only(args.only)
    figure_path(args, f"fig{nums[0]}.png")
    done = {}
    t_all = time.perf_counter()
    for n in nums:
        t0 = time.perf_counter()
        d = paper.figure_data(n, quick=args.quick, steps_per_tc=args.steps_per_tc,
                              progress=not args.quiet)
        path = PLOTS[n](d, figure_path(args, f"fig{n}.png"))
        sec = time.perf_counter() - t0
        print(f"fig. {n:2d}: wrote {path} ({sec:.1f} s)")
        for name, val in d["checks"].items():
            if isinstance(val, dict):
                print(f"         {name}: " + ", ".join(f"{k} {v:.2e}" for k, v in val.items()))
            else:
                print(f"         {name}: {val:.4g}")
        done[n] = dict(figure=path, seconds=sec, checks=d["checks"])
    print(f"{len(done)} figures in {time.perf_counter() - t_all:.1f} s")
    if args.json:
        emit_json(dict(command="figures", quick=args.quick,
                       figures={str(k): v for k, v in done.items()}))
    return 0


# ------------------------------------------------------------- substrate
def cmd_substrate(args):
    """A grain hitting a large frozen grain: deposition vs impact velocity."""
    from ..params import Params  # noqa: PLC0415
    from ..plots.impacts import plot_substrate  # noqa: PLC0415
    from ..scenes.collisions.substrate import substrate  # noqa: PLC0415

    p = Params(k1=args.k1, kp=args.kp, kc=args.kc, phi_f=args.phi_f, damping=args.damping,
               unloading=args.unloading, adhesion=args.mode, fa=args.fa,
               kca=None if args.kca is None else args.kca)
    if args.wall and args.ratio is not None:
        raise ValueError(f"--ratio {args.ratio:g} sizes a substrate grain; --wall is a flat "
                         "substrate without a radius: give one of them")
    increasing_range(args.vmin, args.vmax, "--vmin, --vmax")
    figure_path(args)
    d = substrate(p, radius=args.radius, density=args.density,
                  ratio=50.0 if args.ratio is None else args.ratio, wall=args.wall,
                  n=args.points, vmin=args.vmin, vmax=args.vmax, engine=args.engine,
                  dt=args.dt, steps_per_tc=args.steps_per_tc, progress=not args.quiet)
    g = d["grains"]
    lo, hi = d["v_window"]
    on = "a plane wall" if g.wall else f"a frozen grain a2 = {g.r2:g} m"
    print(f"grain a = {g.radius:g} m on {on} (mr = m1 = {g.mr:.4g} kg, "
          f"a12 = {g.a12:.4g} m); pair_coeff * * {p.pair_coeff()}")
    print(f"engine {d['engine']}" + (f", dt = {d['dt']:.4g} s" if d["dt"] else ""))
    print(f"v_f^a = fa/sqrt(mr kca) = {d['v_fa']:.4g} m/s (eq. 20); "
          f"plastic window chi_c1 v_p .. chi_c2 v_p = {_fmt(lo, '.4g')} .. {_fmt(hi, '.4g')} m/s")
    print(f"{'v (m/s)':>12} {'chi':>10} {'e':>10}  outcome")
    ex = d["exact"]
    e_ex = np.interp(d["velocity"], ex["velocity"], ex["e"])
    rows = []
    for v, chi, e, st, ee in zip(d["velocity"], d["chi"], d["e"], d["stuck"], e_ex):
        print(f"{v:12.4g} {chi:10.4g} {e:10.5f}  {'deposited' if st else 'rebound'}")
        rows.append(dict(velocity=float(v), chi=float(chi), e=float(e), stuck=bool(st),
                         e_exact=float(ee)))
    regimes = [_classify(r, d) for r in d["regimes"]]
    for (a, b), kind in zip(d["regimes"], regimes):
        print(f"deposition for {a:.4g} <= v <= {b:.4g} m/s: {kind}")
    both = "adhesion" in regimes and "plastic window" in regimes
    print("both sticking regimes seen" if both else "NOT both sticking regimes")
    path = plot_substrate(d, figure_path(args))
    print(f"wrote {path}")
    if args.json:
        emit_json(dict(command="substrate", engine=d["engine"], partner=g.partner, mr=g.mr,
                       a12=g.a12, dt=d["dt"], v_fa=d["v_fa"],
                       v_window=list(d["v_window"]), regimes=d["regimes"],
                       regime_kinds=regimes, regimes_exact=d["regimes_exact"],
                       both_regimes=both, table=rows, figure=path))
    return 0


def _classify(interval, d):
    """'adhesion' (starts at the lowest speed, ends near v_f^a), 'plastic window'
    (overlaps [chi_c1, chi_c2] v_p) or 'other'."""
    a, b = interval
    lo, hi = d["v_window"]
    if a <= d["velocity"][0] and b < 10.0 * d["v_fa"]:
        return "adhesion"
    if np.isfinite(lo) and b >= lo and a <= hi:
        return "plastic window"
    return "other"


# -------------------------------------------------------------- register
def register(subparsers):
    """Add demo, impact, sweep, figures and substrate to the ``mesocontact`` parser."""
    fmt = DefaultsHelp

    p = subparsers.add_parser(
        "demo", formatter_class=fmt,
        help="two-grain impacts in LAMMPS vs eq. 27/28 -> restitution.png",
        description="Head-on impacts of two grains with the paper's reference parameters "
                    "(k1 = 100, kp = 500, kc = 100 N/m, phi_f = 0.05, radius 1.1 mm, "
                    "density 2000 kg/m^3) across chi = v_i/v_p, in LAMMPS "
                    "(pair_style gran/luding), compared with eqs. 27/28. Prints the table "
                    "and writes restitution.png.")
    p.add_argument("--points", type=count, default=22, help="number of impacts")
    p.add_argument("--chi-min", type=positive_number, default=0.05, help="smallest chi")
    p.add_argument("--chi-max", type=positive_number, default=10.0, help="largest chi")
    p.add_argument("--steps-per-tc", type=positive_number, default=None, metavar="N",
                   help="dt = t_c(kp)/N (default 100)")
    p.add_argument("--engine", choices=ENGINES, default="lammps", help=ENGINE_HELP)
    p.add_argument("--output", default="restitution.png", help="figure file name")
    p.add_argument("--outdir", default=".", help="directory for the figure")
    _add_common(p)
    p.set_defaults(func=guarded(cmd_demo))

    p = subparsers.add_parser(
        "impact", formatter_class=fmt,
        help="one two-grain (or grain-wall, --wall) impact with your parameters",
        description="One head-on impact of two grains, or with --wall of a grain on a flat "
                    "wall; prints e (eq. 16a), e_n, stuck, dmax, chi and the "
                    "closed forms. --plot writes the force-overlap loop and the energies "
                    "(paper figs. 9 and 16) with the exact solver as the line.")
    _add_params(p)
    _add_grains(p)
    sp = p.add_mutually_exclusive_group(required=True)
    sp.add_argument("--chi", type=positive_number, help="impact speed as chi = v_i/v_p")
    sp.add_argument("--velocity", type=positive_number, help="approach speed at infinity, m/s")
    _add_step(p)
    p.add_argument("--engine", choices=ENGINES, default="lammps", help=ENGINE_HELP)
    p.add_argument("--plot", action="store_true", help="write the loop and energy figure")
    p.add_argument("--duration", type=positive_number, default=2.5,
                   help="length of the plotted trajectory in t_c(k1)")
    p.add_argument("--output", default="impact.png", help="figure file name (with --plot)")
    p.add_argument("--outdir", default=".", help="directory for the figure")
    _add_common(p)
    p.set_defaults(func=guarded(cmd_impact))

    p = subparsers.add_parser(
        "sweep", formatter_class=fmt, help="restitution vs chi or velocity for your parameters",
        description="Impacts (two grains, or a grain on a flat wall with --wall) over a range "
                    "of chi (e_n) or of approach speed (e), with the "
                    "closed forms as the line and, when damping or adhesion make them "
                    "inexact, the exact solver too. Writes sweep.png.")
    _add_params(p)
    _add_grains(p)
    rg = p.add_mutually_exclusive_group()
    rg.add_argument("--chi", nargs=2, type=positive_number, metavar=("LO", "HI"),
                    help="chi range (default 0.05 10)")
    rg.add_argument("--velocity", nargs=2, type=positive_number, metavar=("LO", "HI"),
                    help="approach speed range, m/s")
    p.add_argument("--points", type=count, default=16, help="number of impacts")
    p.add_argument("--linear", dest="log", action="store_false", help="linear spacing and axis")
    _add_step(p)
    p.add_argument("--engine", choices=ENGINES, default="lammps", help=ENGINE_HELP)
    p.add_argument("--exact-line", action="store_true",
                   help="also draw the exact solver (automatic with damping or adhesion)")
    p.add_argument("--output", default="sweep.png", help="figure file name")
    p.add_argument("--outdir", default=".", help="directory for the figure")
    _add_common(p)
    p.set_defaults(func=guarded(cmd_sweep))

    p = subparsers.add_parser(
        "figures", formatter_class=fmt, help="the paper's figures 5-16 as PNG files",
        description="Reproduces figures 5-16 of Singh, Magnanimo & Luding with LAMMPS points "
                    "and theory lines (the exact solver where damping or adhesion inside the "
                    "contact break the closed forms): 5 elastic vs elasto-plastic adhesive, "
                    "6 fa sweep, 7 e_n(chi) with the low-chi approximation, 8 phi_f tuning "
                    "(appendix B), 9 force-overlap loops, 10 sticking overlap, 11 beta vs "
                    "beta*, 12 viscosity, 13/14 power laws, 15 sqrt vs linear unloading, "
                    "16 energies. Writes figN.png and prints the agreement.")
    p.add_argument("--only", default=None, metavar="LIST",
                   help="figure numbers, e.g. 5,7 or 9-12 (default all)")
    p.add_argument("--quick", action="store_true", help="fewer points (seconds per figure)")
    p.add_argument("--steps-per-tc", type=positive_number, default=None, metavar="N",
                   help="dt = t_c(kp)/N (default 100; 400 with adhesion)")
    p.add_argument("--outdir", default=".", help="directory for the figures")
    _add_common(p)
    p.set_defaults(func=guarded(cmd_figures))

    p = subparsers.add_parser(
        "substrate", formatter_class=fmt,
        help="cold spray: a grain on a large frozen grain or a wall, deposition vs velocity",
        description="A grain hits a frozen grain RATIO times larger (a substrate), or with "
                    "--wall a flat wall (fix wall/gran/luding). With "
                    "non-contact adhesion it sticks at low speed (it leaves contact slower "
                    "than v_f^a, eq. 20) and again in the plastic window [chi_c1, chi_c2] "
                    "(eqs. 31, 35); it rebounds in between and above. Writes substrate.png.")
    g = p.add_argument_group("contact parameters")
    g.add_argument("k1", nargs="?", type=float, default=100.0, help="plastic loading stiffness, N/m")
    g.add_argument("kp", nargs="?", type=float, default=500.0, help="limit elastic stiffness, N/m")
    g.add_argument("kc", nargs="?", type=float, default=100.0, help="tensile stiffness, N/m")
    g.add_argument("phi_f", nargs="?", type=float, default=0.05, help="plasticity depth")
    g.add_argument("--damping", type=float, default=0.0, help="normal viscous damping, kg/s")
    g.add_argument("--unloading", choices=("linear", "sqrt"), default="linear",
                   help="k2 interpolation, eq. 10 or eq. 42")
    g.add_argument("--mode", choices=("jumpin", "reversible"), default="jumpin",
                   help="non-contact adhesion mode")
    g.add_argument("--fa", type=positive_number, default=5e-7, help="adhesion force at contact, N")
    g.add_argument("--kca", type=positive_number, default=None, help="adhesion stiffness (default kc)")
    g = p.add_argument_group("grains and speeds")
    g.add_argument("--radius", type=positive_number, default=1.1e-3, help="radius of the grain, m")
    g.add_argument("--density", type=positive_number, default=2000.0, help="kg/m^3 (both grains)")
    g.add_argument("--ratio", type=positive_number, default=None,
                   help="substrate radius / grain radius (default 50)")
    g.add_argument("--wall", action="store_true",
                   help=f"a flat substrate instead of a frozen grain: {WALL}; not with --ratio")
    g.add_argument("--vmin", type=positive_number, default=1e-6, help="slowest impact, m/s")
    g.add_argument("--vmax", type=positive_number, default=2.0, help="fastest impact, m/s")
    g.add_argument("--points", type=count, default=24, help="number of impacts")
    _add_step(p, "t_c(kp)/400 with adhesion")
    p.add_argument("--engine", choices=ENGINES, default="lammps", help=ENGINE_HELP)
    p.add_argument("--output", default="substrate.png", help="figure file name")
    p.add_argument("--outdir", default=".", help="directory for the figure")
    _add_common(p)
    p.set_defaults(func=guarded(cmd_substrate))
