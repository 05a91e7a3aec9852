"""``mesocontact calibrate FILE.csv``: contact parameters from a measured restitution curve.

Thin command-line layer over :mod:`mesocontact.scenes.calibrations.calibration` (the fit and
the LAMMPS check), :mod:`mesocontact.scenes.calibrations.restitution_data` (the CSV file) and
:mod:`mesocontact.plots.calibration` (the figure). Exit codes: 0 a determined
fit, 1 a fit the data do not determine (printed with the reasons), 2 bad input
(the CSV, the options, a fit that needs phi_f > 1 with this k1).
"""

from __future__ import annotations

import argparse
import os
import warnings

import numpy as np

from .common import (DefaultsHelp, adhesion_values, emit_json, figure_path, guarded,
                     nonnegative_int, positive_number)

DESCRIPTION = (
    "Fit the plasticity eta = (kp - k1)/k1, the adhesivity beta = kc/k1 and the plastic "
    "limit velocity v_p (eqs. 13, 25) to measured coefficients of restitution e against "
    "impact velocity with the paper's closed forms (eqs. 27-29; eq. 42 for --unloading sqrt; "
    "the exact solver when --adhesion or --damping is given), and turn them, with your k1, "
    "into the pair_coeff line. FILE.csv: a header line naming the columns velocity,e "
    "(optional sigma: the uncertainty of e), one collision per line, '#' comments; velocity "
    "is the approach speed before contact (m/s), e = 0 marks a pair that stuck. Prints the "
    "fit with its uncertainties (from the fit's Jacobian; --bootstrap N adds a bootstrap) "
    "and why a parameter is not determined if the data leave it open (exit code 1). "
    "--plot writes the data, the fit and a LAMMPS run of the fitted pair_coeff at the "
    "measured velocities (--verify, on with --plot).")


def register(subparsers) -> None:
    """Add ``calibrate`` to the ``mesocontact`` parser."""
    p = subparsers.add_parser(
        "calibrate", formatter_class=DefaultsHelp, description=DESCRIPTION,
        help="fit k1 kp kc phi_f to a measured restitution curve (CSV: velocity,e)")
    p.add_argument("csv", metavar="FILE.csv", help="the measured collisions")
    g = p.add_argument_group("grains and the chosen k1")
    g.add_argument("--radius", type=positive_number, required=True, help="grain radius, m")
    g.add_argument("--density", type=positive_number, required=True, help="grain density, kg/m^3")
    g.add_argument("--k1", type=positive_number, required=True,
                   help="loading stiffness to use, N/m (sets the contact time pi sqrt(mr/k1))")
    g.add_argument("--radius2", type=positive_number, default=None,
                   help="radius of the partner grain (default: equal grains)")
    g.add_argument("--density2", type=positive_number, default=None,
                   help="density of the partner grain (default: equal grains)")
    g.add_argument("--wall", action="store_true",
                   help="a grain against a plane wall: mr = m, a12 = 2 radius")
    g = p.add_argument_group("model")
    g.add_argument("--unloading", choices=("linear", "sqrt"), default="linear",
                   help="k2 rule: eq. 10 (linear) or eq. 42 (sqrt)")
    g.add_argument("--adhesion", nargs=3, metavar=("MODE", "FA", "KCA"), default=None,
                   help="known non-contact adhesion: MODE reversible|jumpin, FA (N), KCA (N/m; "
                        "a number: 'kc' is refused, the fit sets kc); fitted through the "
                        "exact solver")
    g.add_argument("--damping", type=float, default=0.0, metavar="GAMMA_N",
                   help="known normal viscous damping, kg/s (> 0: the exact solver)")
    g = p.add_argument_group("uncertainties")
    s = g.add_mutually_exclusive_group()
    s.add_argument("--sigma", type=positive_number, default=None,
                   help="the uncertainty of every e (overrides a sigma column)")
    s.add_argument("--rel-sigma", type=positive_number, default=None, metavar="R",
                   help="uncertainty R*e for each e, at least 1e-3 (stuck points: 1e-3)")
    g.add_argument("--bootstrap", type=nonnegative_int, default=0, metavar="N",
                   help="also a wild bootstrap: N refits with the residual signs flipped at "
                        "random (the velocities kept)")
    g.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the bootstrap")
    g = p.add_argument_group("output")
    g.add_argument("--plot", action="store_true", help="write the figure (data, fit, LAMMPS)")
    g.add_argument("--verify", action=argparse.BooleanOptionalAction, default=None,
                   help="run the fitted pair_coeff in LAMMPS at the measured velocities "
                        "(default: on with --plot)")
    g.add_argument("--steps-per-tc", type=positive_number, default=None, metavar="N",
                   help="LAMMPS check: dt = t_c(kp)/N (default 100; 400 with adhesion)")
    g.add_argument("--table", action="store_true",
                   help="print each collision: velocity, chi, e measured, fitted (, LAMMPS)")
    g.add_argument("--output", default="calibration.png", help="figure file name")
    g.add_argument("--outdir", default=".", help="directory for the figure")
    g.add_argument("--json", action="store_true",
                   help="print one JSON object last: k1 kp kc phi_f eta beta v_p at the top level")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=guarded(cmd_calibrate))


def _sigma(args, data):
    from ..scenes.calibrations.restitution_data import relative_sigma  # noqa: PLC0415

    if args.sigma is not None:
        return args.sigma
    if args.rel_sigma is not None:
        return relative_sigma(data.e, args.rel_sigma)
    return data.sigma


def _adhesion(args):
    if args.adhesion is None:
        return {}
    mode, fa, kca = args.adhesion
    if mode not in ("reversible", "jumpin"):
        raise ValueError(f"--adhesion MODE ({mode!r}) must be reversible or jumpin")
    fa, kca = adhesion_values(fa, kca)
    if kca is None:
        # impact and sweep know kc; here kc is what the fit determines
        raise ValueError("--adhesion KCA 'kc' (kca = kc) does not apply to calibrate: the fit "
                         "determines kc, and the pull-in/pull-off (eqs. 16b, 17) it fits "
                         "through need a known kca: give KCA in N/m")
    return dict(adhesion=mode, fa=fa, kca=kca)


def cmd_calibrate(args) -> int:
    """Read, fit, print; optionally check in LAMMPS and plot."""
    from ..scenes.calibrations import calibration  # noqa: PLC0415
    from ..scenes.calibrations.restitution_data import read_csv  # noqa: PLC0415

    data = read_csv(args.csv)
    if args.plot:
        figure_path(args)
    with warnings.catch_warnings():   # the notes are printed below, not as Python warnings
        warnings.simplefilter("ignore", calibration.CalibrationWarning)
        cal = calibration.calibrate(
            data.velocity, data.e, args.radius, args.density, args.k1, args.unloading,
            radius2=args.radius2, density2=args.density2, wall=args.wall,
            sigma=_sigma(args, data), damping=args.damping, bootstrap=args.bootstrap,
            seed=args.seed, **_adhesion(args))
    _print_fit(args, data, cal)

    verify = args.plot if args.verify is None else args.verify
    check = None
    if verify:
        check = calibration.verify(cal, steps_per_tc=args.steps_per_tc,
                                   progress=not args.quiet, params=cal.rounded())
        style = "fix wall/gran/luding" if cal.wall else "pair_style gran/luding"
        print(f"LAMMPS check of that line ({style}, dt = t_c(kp)/"
              f"{check['steps_per_tc']:g}) at the {len(data)} measured velocities: "
              f"max |e_LAMMPS - e_fit| = "
              f"{check['max_diff_fit']:.2e}, max |e_LAMMPS - e_measured| = "
              f"{check['max_diff_data']:.2e}")
    if args.table:
        _print_table(cal, check)
    figure = None
    if args.plot:
        from ..plots.calibration import plot_calibration  # noqa: PLC0415

        d = calibration.figure_data(cal, check, title=f"calibration from "
                                    f"{os.path.basename(args.csv)} ({len(data)} collisions)")
        figure = plot_calibration(d, figure_path(args))
        print(f"wrote {figure}")
    if args.json:
        out = cal.to_dict()
        out.update(source=args.csv, figure=figure, verify=None if check is None else {
            k: check[k] for k in ("max_diff_fit", "max_diff_data", "dt", "steps_per_tc",
                                  "engine", "e")})
        emit_json(out)
    return 1 if cal.degenerate else 0


def _print_fit(args, data, cal):
    n_stuck = int(data.stuck.sum())
    v = data.velocity
    geometry = ("a grain on a plane wall" if cal.wall else
                "two equal grains" if args.radius2 is None and args.density2 is None
                else "two grains")
    print(f"calibration from {args.csv}: {len(data)} collisions ({n_stuck} stuck), "
          f"approach speeds {v.min():.4g} .. {v.max():.4g} m/s")
    print(f"{geometry}: radius {args.radius:g} m, density {args.density:g} kg/m^3; "
          f"mr = {cal.mr:.4g} kg, a12 = {cal.a12:.4g} m")
    model = ("closed forms, eqs. 27-29" + (" with eq. 42 (sqrt unloading)"
                                            if args.unloading == "sqrt" else ""))
    if cal.method == "exact solver":
        model = "exact solver (adhesion/damping inside the contact), started from the " + model
    weights = ("given sigma" if cal.data.sigma is not None
               else "unweighted; uncertainties from the scatter about the fit")
    print(f"model: {model}; least squares ({weights})")
    print()
    print("fitted (+/- 1 sigma from the Jacobian"
          + (f"; bootstrap of {cal.bootstrap['n']}" if cal.bootstrap else "") + "):")
    s, p = cal.sigma, cal.params
    rows = [("eta", cal.eta, s["eta"], "plasticity (kp - k1)/k1, eq. 25"),
            ("beta", cal.beta, s["beta"], "adhesivity kc/k1, eq. 25"),
            ("v_p", cal.v_p, s["v_p"], "plastic limit velocity, m/s, eq. 13")]
    for name, x, sd, what in rows:
        extra = ""
        if cal.bootstrap:
            b = cal.bootstrap
            extra = (f"  [bootstrap sd {b['std'][name]:.2g}; 16-84%: {b['p16'][name]:.4g} .. "
                     f"{b['p84'][name]:.4g}]")
        flag = "" if cal.determined[name] else "   NOT DETERMINED"
        print(f"  {name:<5}= {x:<11.5g} +/- {sd:<9.2g} {what}{flag}{extra}")
    print(f"  k1 = {p.k1:.6g} N/m (given), kp = {p.kp:.6g} +/- {s['kp']:.2g} N/m, "
          f"kc = {p.kc:.6g} +/- {s['kc']:.2g} N/m, phi_f = {p.phi_f:.5g} +/- {s['phi_f']:.2g}")
    chi2 = f", reduced chi^2 {cal.chi2_reduced:.3g}" if cal.chi2_reduced is not None else ""
    print(f"residual e_fit - e: rms {cal.residual_rms:.3g}, max {cal.residual_max:.3g} "
          f"(dof {cal.dof}{chi2})")
    w = cal.window
    if w is None:
        print("sticking window: none (beta < beta* = 1/(eta - 1), eq. 39)")
    else:
        inside = int(np.sum((v >= w[0]) & (v <= w[1])))
        print(f"sticking window (eqs. 31, 35): {w[0]:.4g} .. {w[1]:.4g} m/s; "
              f"{inside} collisions inside, {n_stuck} stuck")
    print(f"time step: t_c(kp) = {p.contact_time(cal.mr, 'kp'):.4g} s, "
          f"Params.recommended_dt = {p.recommended_dt(cal.mr):.4g} s")
    print()
    print(f"pair_coeff * * {cal.rounded().pair_coeff()}")
    for note in cal.notes:
        print(f"WARNING: {note}")
    if cal.degenerate:
        print("WARNING: degenerate data: the fit above is one of many that match them; "
              "exit code 1")


def _print_table(cal, check):
    v, e = cal.data.velocity, cal.data.e
    fit, chi = cal.curve(v), cal.chi
    head = f"{'velocity':>11} {'chi':>9} {'e':>8} {'e_fit':>8}"
    print(head + (f" {'e_LAMMPS':>9}" if check else ""))
    for i in range(v.size):
        row = f"{v[i]:11.5g} {chi[i]:9.4g} {e[i]:8.4f} {fit[i]:8.4f}"
        print(row + (f" {check['e'][i]:9.4f}" if check else ""))
