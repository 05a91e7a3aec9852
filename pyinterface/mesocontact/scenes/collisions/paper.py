"""The data of the paper's figures 5-16, from LAMMPS, the closed forms and the exact solver.

The paper: Singh, Magnanimo & Luding, "Mesoscale contact models for sticky
particles" (Granular Matter, 2014).

``figure_data(n)`` (or ``FIGURES[n]()``) returns one dict per figure: the curves and
points to draw (:mod:`mesocontact.plots.impacts` draws them) and ``checks``, how far
the LAMMPS points lie from the lines.
"""

from __future__ import annotations

import math

import numpy as np

from ... import theory
from ...params import Params
from ...timestep import warn_once
from .sweeps import (ADHESIVE_STEPS_PER_TC, Grains, _progress, demo_chis, exact_sweep,
                     first_outward_stop, restitution_sweep, theory_sweep, trajectory)

__all__ = ["FIGURES", "figure_data", "REF_ADH_FA"]

REF_ADH_FA = 5e-7  # N, the paper's Fig. 5 non-contact adhesion force


def _n(quick, full, short):
    return short if quick else full


def _check(points, line):
    """max |points - line| over finite pairs (NaN if none)."""
    d = np.abs(np.asarray(points, dtype=float) - np.asarray(line, dtype=float))
    d = d[np.isfinite(d)]
    return float(d.max()) if d.size else math.nan


def fig5(quick=False, steps_per_tc=None, progress=False):
    """Fig. 5: e vs v_inf, elastic adhesive vs elasto-plastic adhesive (jump-in, fa = 5e-7 N).

    Lines: the exact solver (solid; fa acts inside the contact) and the closed
    form e = eps_o e_n (eq. 16b with eps_i = 1, dotted; neglects fa in contact).
    """
    g = Grains()
    spt = steps_per_tc or ADHESIVE_STEPS_PER_TC
    models = {
        "elastic adhesive": Params(k1=100.0, kp=100.0, kc=100.0, phi_f=0.05,
                                   adhesion="jumpin", fa=REF_ADH_FA),
        "elasto-plastic adhesive": Params.reference(adhesion="jumpin", fa=REF_ADH_FA),
    }
    vline = np.geomspace(1e-5, 1.0, _n(quick, 240, 80))
    vpts = np.geomspace(1.2e-5, 0.9, _n(quick, 16, 7))
    curves, checks = {}, {}
    for name, p in models.items():
        ex = exact_sweep(p, g, velocity=vline)
        th = theory_sweep(p, g, velocity=vline)
        pts = restitution_sweep(p, g, velocity=vpts, steps_per_tc=spt, progress=progress,
                                desc=f"fig 5 {name}")
        exp = exact_sweep(p, g, velocity=vpts)
        curves[name] = dict(line_v=vline, exact=ex["e"], theory=th["e"], v=vpts, e=pts["e"],
                            e_exact=exp["e"])
        checks[name] = _check(pts["e"], exp["e"])
    return dict(curves=curves, v_fa=models["elastic adhesive"].v_f_a(g.mr),
                checks={"max |e_lammps - e_exact|": checks}, steps_per_tc=spt)


def fig6(quick=False, steps_per_tc=None, progress=False):
    """Fig. 6: e vs v_inf for several fa (jump-in), reference contact parameters."""
    g = Grains()
    spt = steps_per_tc or ADHESIVE_STEPS_PER_TC
    fas = [0.0, 1e-7, 1e-5, 1e-4, 5e-4, 1e-3]
    vline = np.geomspace(1e-6, 1.0, _n(quick, 200, 70))
    vpts = np.geomspace(1.5e-6, 0.8, _n(quick, 10, 5))
    curves, checks = {}, {}
    for fa in fas:
        p = Params.reference() if fa == 0 else Params.reference(adhesion="jumpin", fa=fa)
        ex = exact_sweep(p, g, velocity=vline)
        th = theory_sweep(p, g, velocity=vline)
        # the time-stepping drivers start the pair at the edge of the interaction range
        # |delta_a| = fa/kca, which with jump-in it crosses force-free: skip speeds that
        # would drift for more than 10 contact times (the exact solver covers them)
        v_ok = vpts[-p.delta_a / vpts <= 10.0 * p.contact_time(g.mr, "k1")]
        pts = restitution_sweep(p, g, velocity=v_ok, steps_per_tc=spt, progress=progress,
                                desc=f"fig 6 fa={fa:g}")
        exp = exact_sweep(p, g, velocity=v_ok)
        curves[fa] = dict(line_v=vline, exact=ex["e"], theory=th["e"], v=v_ok, e=pts["e"],
                          v_fa=p.v_f_a(g.mr))
        checks[f"fa={fa:g}"] = _check(pts["e"], exp["e"])
    return dict(curves=curves, checks={"max |e_lammps - e_exact|": checks}, steps_per_tc=spt)


def fig7(quick=False, steps_per_tc=None, progress=False):
    """Fig. 7: e_n(chi), eq. 27 (chi < 1), eq. 28 (chi > 1), low-chi approximation
    1 - eta chi/2, LAMMPS points; reference set (eta = 4, beta = 1)."""
    p, g = Params.reference(), Grains()
    line = np.geomspace(1e-4, 30.0, 800)
    c1, c2 = theory.chi_c1(p.eta, p.beta), theory.chi_c2(p.eta, p.beta)
    line = np.unique(np.concatenate([line, [c1, 1.0, c2]]))
    chis = demo_chis(p, _n(quick, 24, 8), 1e-4, 30.0, inside=_n(quick, 3, 1))
    pts = restitution_sweep(p, g, chi=chis, steps_per_tc=steps_per_tc, progress=progress,
                            desc="fig 7")
    th = theory.restitution(p.eta, p.beta, chis)
    return dict(line_chi=line, e_line=theory.restitution(p.eta, p.beta, line),
                low_chi=theory.restitution_low_chi(p.eta, line), chi=chis, e=pts["e_n"],
                window=(c1, c2), eta=p.eta, beta=p.beta,
                checks={"max |e_n lammps - eq. 27/28|": _check(pts["e_n"], th)})


def fig8(quick=False, steps_per_tc=None, progress=False):
    """Fig. 8: e_n vs chi (scaled with the phi_f = 0.05 v_p) for phi_f = 0.05, 0.1,
    0.5, 1 with kp re-tuned by appendix B (Params.tuned), keeping slow collisions."""
    g = Grains()
    base = Params.reference()
    vp0 = base.v_p(g.mr, g.a12)
    line = np.geomspace(1e-4, 100.0, 800)
    all_chis = np.geomspace(1e-3, 60.0, _n(quick, 11, 5))
    curves, checks = {}, {}
    for phi in (0.05, 0.1, 0.5, 1.0):
        p = base if phi == 0.05 else base.tuned(phi)
        scale = vp0 / p.v_p(g.mr, g.a12)  # chi' = chi * v_p(0.05) / v_p(phi_f)
        e_line = theory.restitution(p.eta, p.beta, line * scale, p.unloading)
        # LAMMPS points only while the overlap stays below the reduced radius (beyond
        # that the spheres' centres approach each other: geometry, not the law, fails)
        dmax = theory.max_overlap(p.eta, all_chis * scale) * p.delta_p(g.a12)
        chis = all_chis[dmax <= g.a12]
        pts = restitution_sweep(p, g, chi=chis * scale, steps_per_tc=steps_per_tc,
                                progress=progress, desc=f"fig 8 phi_f={phi:g}")
        th = theory.restitution(p.eta, p.beta, chis * scale)
        curves[phi] = dict(kp=p.kp, line_chi=line, e_line=e_line, chi=chis, e=pts["e_n"])
        checks[f"phi_f={phi:g} (kp={p.kp:.6g})"] = _check(pts["e_n"], th)
    below = line < 1.0
    spread = max(float(np.max(np.abs(c["e_line"][below] - curves[0.05]["e_line"][below])))
                 for c in curves.values())
    return dict(curves=curves, checks={"max |e_n lammps - eq. 27/28|": checks,
                                       "max spread of the tuned curves for chi < 1": spread})


def _contact_deviation(lam, ex):
    """max |delta_engine - delta_exact| / delta_p over the first contact (after it, a
    slightly different rebound speed makes free flights drift apart linearly)."""
    keep = lam["t"] <= min(ex["t_separation"], ex["t"][-1])
    d_ex = np.interp(lam["t"][keep], ex["t"], ex["delta"])
    return float(np.max(np.abs(lam["delta"][keep] - d_ex)) / lam["delta_p"])


def _loops(chis, p, g, quick, steps_per_tc, durations=None):
    out = []
    tc1 = p.contact_time(g.mr, "k1")
    for i, chi in enumerate(chis):
        dur = (durations[i] if durations is not None else 2.5) * tc1
        lam = trajectory(p, g, chi=chi, engine="lammps", steps_per_tc=steps_per_tc, duration=dur)
        ex = trajectory(p, g, chi=chi, engine="exact", duration=dur,
                        samples=_n(quick, 4000, 1500))
        dev = _contact_deviation(lam, ex)
        out.append(dict(chi=chi, lammps=lam, exact=ex, max_delta_dev=dev))
    return out


def fig9(quick=False, steps_per_tc=None, progress=False):
    """Fig. 9: force-overlap loops at chi = 0.34, 0.69, 1.1, 1.37 (reference set)."""
    p, g = Params.reference(), Grains()
    loops = _loops([0.34, 0.69, 1.1, 1.37], p, g, quick, steps_per_tc)
    return dict(loops=loops, params=p, a12=g.a12, delta_p=p.delta_p(g.a12),
                checks={"max |delta_lammps - delta_exact| / delta_p in contact":
                        {f"chi={lp['chi']}": lp["max_delta_dev"] for lp in loops}})


def fig16(quick=False, steps_per_tc=None, progress=False):
    """Fig. 16: kinetic and (plastic / available) potential energy vs time, chi = 0.34, 0.69."""
    p, g = Params.reference(), Grains()
    loops = _loops([0.34, 0.69], p, g, quick, steps_per_tc, durations=[1.6, 2.5])
    checks = {}
    for lp in loops:
        lam, ex = lp["lammps"], lp["exact"]
        e0 = 0.5 * g.mr * lam["vn"][0] ** 2
        ke_ex = np.interp(lam["t"], ex["t"], ex["ke"])
        checks[f"chi={lp['chi']}"] = float(np.max(np.abs(lam["ke"] - ke_ex)) / e0)
    return dict(loops=loops, params=p,
                checks={"max |KE_lammps - KE_exact| / KE_0": checks})


def fig10(quick=False, steps_per_tc=None, progress=False):
    """Fig. 10: sticking overlap delta_c/delta_p vs chi in the window (eqs. 33, 37, 38)."""
    p, g = Params.reference(), Grains()
    c1, c2 = theory.chi_c1(p.eta, p.beta), theory.chi_c2(p.eta, p.beta)
    line = np.linspace(c1, c2, 500)
    chis = np.linspace(c1, c2, _n(quick, 12, 5) + 2)[1:-1]
    dp = p.delta_p(g.a12)
    dc = np.full(chis.size, np.nan)
    tc1 = p.contact_time(g.mr, "k1")
    for i in _progress(range(chis.size), total=chis.size, desc="fig 10", progress=progress):
        tr = trajectory(p, g, chi=float(chis[i]), steps_per_tc=steps_per_tc, duration=2.0 * tc1)
        dc[i] = first_outward_stop(tr["t"], tr["delta"], tr["vn"])[1] / dp
    th = theory.sticking_overlap(p.eta, p.beta, chis, formula="paper")
    ex = exact_sweep(p, g, chi=chis)["delta_c"] / dp
    paper = theory.sticking_overlap(p.eta, p.beta, line, formula="paper")
    paper[[0, -1]] = 0.0  # the window edges, where e_n = 0 (eqs. 31, 35)
    return dict(line_chi=line, paper=paper,
                exact_formula=theory.sticking_overlap(p.eta, p.beta, line),
                chi=chis, delta_c=dc, window=(c1, c2),
                max_overlap=theory.max_sticking_overlap(p.eta, p.beta),
                delta_c_exact=ex,
                checks={"max |delta_c lammps - eqs. 33/37| / delta_p": _check(dc, th),
                        "max |delta_c lammps - exact solver| / delta_p": _check(dc, ex),
                        "eq. 38 delta_c^max/delta_p": theory.max_sticking_overlap(p.eta, p.beta),
                        "max of lammps points": float(np.nanmax(dc))})


def fig11(quick=False, steps_per_tc=None, progress=False):
    """Fig. 11: e_n(chi) for beta below, at and above beta* = 1/(eta - 1) (eta = 4)."""
    g = Grains()
    line = np.unique(np.concatenate([np.geomspace(1e-2, 10.0, 600), [1.0]]))
    chis = np.geomspace(1.3e-2, 9.0, _n(quick, 12, 5))
    curves, checks = {}, {}
    for kc, label in ((10.0, "beta < beta*"), (100.0 / 3.0, "beta = beta*"), (100.0, "beta > beta*")):
        p = Params(k1=100.0, kp=500.0, kc=kc, phi_f=0.05)
        pts = restitution_sweep(p, g, chi=chis, steps_per_tc=steps_per_tc, progress=progress,
                                desc=f"fig 11 {label}")
        th = theory.restitution(p.eta, p.beta, chis)
        curves[label] = dict(beta=p.beta, line_chi=line,
                             e_line=theory.restitution(p.eta, p.beta, line), chi=chis,
                             e=pts["e_n"])
        checks[f"beta={p.beta:.4g}"] = _check(pts["e_n"], th)
    return dict(curves=curves, beta_star=theory.beta_star(4.0),
                checks={"max |e_n lammps - eq. 27/28|": checks})


def fig12(quick=False, steps_per_tc=None, progress=False):
    """Fig. 12: chi = 1, kc = 10, 33.33, 100 (beta <, =, > beta*), gamma_n = 0 and 5e-3:
    force-overlap and delta(t)/delta_p. Lines: exact solver; points: LAMMPS."""
    g = Grains()
    rows, checks = [], {}
    for kc in (10.0, 100.0 / 3.0, 100.0):
        row = {}
        for gamma in (0.0, 5e-3):
            p = Params(k1=100.0, kp=500.0, kc=kc, phi_f=0.05, damping=gamma)
            tc1 = math.pi * math.sqrt(g.mr / p.k1)
            lam = trajectory(p, g, chi=1.0, steps_per_tc=steps_per_tc,
                             duration=_n(quick, 8.0, 4.0) * tc1)
            ex = trajectory(p, g, chi=1.0, engine="exact", duration=lam["t"][-1],
                            samples=_n(quick, 4000, 1500))
            dev = _contact_deviation(lam, ex)
            row[gamma] = dict(lammps=lam, exact=ex, params=p, max_delta_dev=dev)
            checks[f"kc={kc:.4g} gamma={gamma:g}"] = dev
        rows.append(dict(kc=kc, beta=kc / 100.0, runs=row))
    return dict(rows=rows, checks={"max |delta_lammps - delta_exact| / delta_p in contact": checks})


def _powerlaw_sweeps(cases, chis, g, steps_per_tc, progress, desc):
    curves, checks = {}, {}
    for key, p in cases.items():
        pts = restitution_sweep(p, g, chi=chis, steps_per_tc=steps_per_tc, progress=progress,
                                desc=f"{desc} {key}")
        th = theory.restitution(p.eta, p.beta, chis, p.unloading)
        curves[key] = dict(params=p, chi=chis, e=pts["e_n"], e_theory=th)
        ok = th > 0
        rel = np.abs(pts["e_n"][ok] - th[ok]) / th[ok]
        checks[key] = float(rel.max()) if rel.size else math.nan
    return curves, checks


def fig13(quick=False, steps_per_tc=None, progress=False):
    """Fig. 13: log-log e_n(chi) for beta = 0, eta = 5, 50, 500, with eq. 40 (eta chi)^(-1/2)."""
    g = Grains()
    line = np.geomspace(1e-3, 1.0, 400)
    chis = np.geomspace(1e-3, 0.9, _n(quick, 9, 4))
    cases = {eta: Params(k1=100.0, kp=100.0 * (1 + eta), kc=0.0, phi_f=0.05) for eta in (5, 50, 500)}
    curves, checks = _powerlaw_sweeps(cases, chis, g, steps_per_tc, progress, "fig 13 eta=")
    for eta, c in curves.items():
        c["line_chi"] = line
        c["e_line"] = theory.restitution(eta, 0.0, line)
        c["approx"] = theory.restitution_high_chi(eta, 0.0, line)
    return dict(curves=curves, checks={"max relative |e_n lammps - eq. 27|": checks})


def fig14(quick=False, steps_per_tc=None, progress=False):
    """Fig. 14: log-log e_n(chi), eta = 50, beta = 0.01, 0.1, 1, with eq. 41 and the
    chi^(-1/4), chi^(-1/2) guides."""
    g = Grains()
    line = np.geomspace(1e-3, 1.0, 400)
    chis = np.geomspace(1e-3, 0.9, _n(quick, 9, 4))
    cases = {b: Params(k1=100.0, kp=5100.0, kc=100.0 * b, phi_f=0.05) for b in (0.01, 0.1, 1.0)}
    curves, checks = _powerlaw_sweeps(cases, chis, g, steps_per_tc, progress, "fig 14 beta=")
    for b, c in curves.items():
        c["line_chi"] = line
        c["e_line"] = theory.restitution(50.0, b, line)
        c["approx"] = theory.restitution_high_chi(50.0, b, line)
    return dict(curves=curves, line_chi=line, eta=50.0,
                checks={"max relative |e_n lammps - eq. 27| (e_n > 0)": checks})


def fig15(quick=False, steps_per_tc=None, progress=False):
    """Fig. 15: semi-log e_n(chi), eta = 50, beta = 0, linear (eq. 10) vs sqrt (eq. 42)
    unloading, with the chi^(-1/2) (eq. 40) and chi^(-1/4) (eq. 43) approximations."""
    g = Grains()
    line = np.geomspace(1e-3, 1.0, 400)
    chis = np.geomspace(1e-3, 0.9, _n(quick, 9, 4))
    cases = {u: Params(k1=100.0, kp=5100.0, kc=0.0, phi_f=0.05, unloading=u)
             for u in ("linear", "sqrt")}
    curves, checks = _powerlaw_sweeps(cases, chis, g, steps_per_tc, progress, "fig 15")
    for u, c in curves.items():
        c["line_chi"] = line
        c["e_line"] = theory.restitution(50.0, 0.0, line, u)
        c["approx"] = theory.restitution_high_chi(50.0, 0.0, line, u)
    return dict(curves=curves, checks={"max relative |e_n lammps - eq. 27/42|": checks})


#: figure number -> data function (same keyword arguments: quick, steps_per_tc, progress)
FIGURES = {5: fig5, 6: fig6, 7: fig7, 8: fig8, 9: fig9, 10: fig10, 11: fig11, 12: fig12,
           13: fig13, 14: fig14, 15: fig15, 16: fig16}


def figure_data(number: int, *, quick=False, steps_per_tc=None, progress=False) -> dict:
    """The data of paper figure ``number`` (5-16), computed with LAMMPS and the lines."""
    if number not in FIGURES:
        raise ValueError(f"figure ({number!r}) must be one of {sorted(FIGURES)}")
    with warn_once():     # several sweeps at one step: one time-step warning
        return FIGURES[number](quick=quick, steps_per_tc=steps_per_tc, progress=progress)
