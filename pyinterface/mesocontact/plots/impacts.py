"""Plots of impacts and of the paper's figures 5-16 (PNG files).

Every function takes data (the dicts of :mod:`mesocontact.scenes.collisions.sweeps`,
:mod:`~mesocontact.scenes.collisions.paper`, :mod:`~mesocontact.scenes.collisions.substrate`) and a
file path, draws with matplotlib's object API (``matplotlib.figure.Figure``
on the Agg canvas: no pyplot, no global backend state, no display) and
returns the path it wrote. Nothing here runs a simulation.

Style: theory / exact-solver lines, LAMMPS as open circles, the sticking
window shaded.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_restitution", "plot_sweep", "plot_impact", "plot_substrate", "PLOTS"]

LAMMPS_STYLE = dict(ls="none", marker="o", mfc="none", ms=6, mew=1.3)
COLORS = ["tab:red", "tab:green", "tab:blue", "tab:purple", "tab:orange", "tab:brown"]


def _figure(nrows=1, ncols=1, size=(6.4, 4.6)):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _save(fig, path):
    fig.savefig(path, dpi=120)
    return str(path)


def _along(x, y, n=120):
    """Indices of about ``n`` points evenly spaced along the path (x, y) in axis units,
    so markers do not pile up where a trajectory dwells (e.g. a sticking oscillation)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size < 3:
        return np.arange(x.size)
    sx = np.ptp(x) or 1.0
    sy = np.ptp(y) or 1.0
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x) / sx, np.diff(y) / sy))])
    if s[-1] == 0.0:
        return np.array([0])
    marks = np.linspace(0.0, s[-1], n)
    idx = np.searchsorted(s, marks)
    return np.unique(np.clip(idx, 0, x.size - 1))


def _window(ax, window, label=r"sticking window $[\chi_{c1}, \chi_{c2}]$"):
    lo, hi = window
    if lo is not None and np.isfinite(lo) and np.isfinite(hi) and hi > lo:
        ax.axvspan(lo, hi, color="0.85", zorder=0, label=label)


# ------------------------------------------------------------------ demo
def plot_restitution(d, path="restitution.png"):
    """Demo figure: e_n vs chi, eq. 27/28 line, engine points, sticking window shaded."""
    fig, ax = _figure()
    ax = ax[0, 0]
    _window(ax, d["window"])
    ax.plot(d["line_chi"], d["line_e"], "k-", lw=1.6, label="theory, eqs. 27-29")
    ax.plot(d["chi"], d["e"], color="tab:red",
            label=f"{d.get('engine', 'lammps')}, dt = t$_c$(k$_p$)/{d['steps_per_tc']:g}",
            **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\chi = v_i / v_p$")
    ax.set_ylabel(r"$e_n$")
    ax.set_ylim(-0.02, 1.02)
    p = d.get("params")
    title = "two-grain impacts, reference set"
    if p is not None:
        title += rf" ($\eta$ = {p.eta:g}, $\beta$ = {p.beta:g})"
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize=9)
    ax.text(0.98, 0.03, f"max |e - theory| = {d['max_abs_diff']:.1e}", transform=ax.transAxes,
            ha="right", va="bottom", fontsize=9)
    return _save(fig, path)


def plot_sweep(d, path="sweep.png", *, title=None):
    """e (or e_n) vs chi or velocity: lines (theory and/or exact) and engine points.

    ``d``: ``x`` (engine points), ``e``, ``xlabel``, ``lines`` (list of
    ``(x, y, label, style)``), optional ``window`` (in x units), ``log``.
    """
    fig, ax = _figure()
    ax = ax[0, 0]
    if d.get("window") is not None:
        _window(ax, d["window"])
    for x, y, label, style in d.get("lines", []):
        ax.plot(x, y, style, lw=1.5, label=label)
    ax.plot(d["x"], d["e"], color="tab:red", label=d.get("label", "engine"), **LAMMPS_STYLE)
    if d.get("log", True):
        ax.set_xscale("log")
    ax.set_xlabel(d["xlabel"])
    ax.set_ylabel(d.get("ylabel", "e"))
    ax.set_ylim(-0.02, 1.02)
    if title:
        ax.set_title(title)
    ax.legend(fontsize=9)
    return _save(fig, path)


def _branch_lines(ax, p, a12, dmax_over_dp):
    """The k1, kp limit and -kc tensile lines of Fig. 9 in units delta_p, k1 delta_p."""
    x = np.linspace(0.0, max(1.05 * dmax_over_dp, 1.0), 50)
    eta1 = p.kp / p.k1
    dp0 = p.delta_p0(a12) / p.delta_p(a12)
    ax.plot(x[x <= 1.0], x[x <= 1.0], ":", color="0.4", lw=1, label=r"$k_1$")
    xl = x[x >= 1.0]
    if xl.size > 1:
        ax.plot(xl, eta1 * (xl - dp0), "--", color="0.4", lw=1, label=r"$k_p$ limit")
    xt = np.linspace(0.0, dmax_over_dp, 20)
    ax.plot(xt, -p.kc / p.k1 * xt, "-.", color="0.4", lw=1, label=r"$-k_c$")


def plot_impact(lam, path="impact.png", *, exact=None, params=None, a12=None, title=None):
    """Force-overlap loop (Fig. 9 style) and energy-time curves (Fig. 16 style).

    ``lam``/``exact``: :func:`sweeps.trajectory` dicts (engine / exact solver).
    """
    fig, ax = _figure(1, 2, size=(11.5, 4.4))
    dp = lam["delta_p"]
    fs = params.k1 * dp if params is not None else 1.0
    a, b = ax[0]
    if exact is not None:
        m = exact["delta"] > min(0.0, params.delta_a if params else 0.0) - 1e-30
        a.plot(exact["delta"][m] / dp, exact["fn"][m] / fs, "k-", lw=1.3, label="exact solver")
    m = lam["delta"] > (params.delta_a if params is not None else 0.0)
    x, y = lam["delta"][m] / dp, lam["fn"][m] / fs
    k = _along(x, y, 100)
    a.plot(x[k], y[k], "o", color="tab:red", mfc="none", ms=4, label=lam["engine"])
    if params is not None and a12 is not None and not params.elastic:
        _branch_lines(a, params, a12, float(np.max(lam["delta"])) / dp)
    a.axhline(0.0, color="0.7", lw=0.6)
    a.set_xlabel(r"$\delta / \delta_p$")
    a.set_ylabel(r"$f / (k_1 \delta_p)$")
    a.legend(fontsize=8)
    e0 = lam["ke"][0] if lam["ke"][0] > 0 else 1.0
    t0 = lam["t"] * 1e3
    if exact is not None:
        te = exact["t"] * 1e3
        b.plot(te, exact["ke"] / e0, "k-", lw=1.2, label="kinetic (exact)")
        b.plot(te, exact["pe"] / e0, "k--", lw=1.2, label="available potential (exact)")
        if params is not None and params.damping == 0 and not params.elastic:
            b.plot(te, exact["pe_plastic"] / e0, "k:", lw=1.2, label="plastic potential (exact)")
    step = max(1, lam["t"].size // 120)
    b.plot(t0[::step], lam["ke"][::step] / e0, "o", color="tab:red", mfc="none", ms=3.5,
           label=f"kinetic ({lam['engine']})")
    b.plot(t0[::step], lam["pe"][::step] / e0, "s", color="tab:blue", mfc="none", ms=3.5,
           label=f"available ({lam['engine']})")
    b.set_xlabel("t (ms)")
    b.set_ylabel(r"$E / E_{kin,0}$")
    b.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def plot_substrate(d, path="substrate.png"):
    """Cold-spray picture: e and deposition (sticking) vs impact velocity."""
    fig, ax = _figure(2, 1, size=(7.0, 6.4))
    a, b = ax[0, 0], ax[1, 0]
    ex = d["exact"]
    lo, hi = d["v_window"]
    for axis in (a, b):
        if np.isfinite(lo):
            axis.axvspan(lo, hi, color="0.85", zorder=0,
                         label=r"plastic window $[\chi_{c1}, \chi_{c2}] v_p$")
        if d["v_fa"] > 0:
            axis.axvspan(ex["velocity"][0], d["v_fa"], color="tab:cyan", alpha=0.2, zorder=0,
                         label=r"$v < v_f^a$ (eq. 20)")
        axis.set_xscale("log")
    a.plot(ex["velocity"], ex["e"], "k-", lw=1.4, label="exact solver")
    a.plot(d["velocity"], d["e"], color="tab:red", label=d.get("engine", "lammps"),
           **LAMMPS_STYLE)
    a.set_ylabel("e")
    a.set_ylim(-0.02, 1.02)
    g = d["grains"]
    on = "a plane wall" if g.wall else f"a frozen grain {g.r2 / g.radius:g} times larger"
    a.set_title(f"grain (a = {g.radius:g} m) on {on}")
    a.legend(fontsize=8, loc="center left")
    b.step(ex["velocity"], ex["stuck"].astype(float), "k-", where="mid", lw=1.2,
           label="exact solver")
    b.plot(d["velocity"], d["stuck"].astype(float), color="tab:red",
           label=d.get("engine", "lammps"), **LAMMPS_STYLE)
    b.set_yticks([0, 1], ["rebound", "deposited"])
    b.set_ylim(-0.2, 1.2)
    b.set_xlabel(r"impact velocity $v_i^\infty$ (m/s)")
    return _save(fig, path)


# ======================================================== paper figures
def fig5(d, path="fig5.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    for (name, c), col in zip(d["curves"].items(), ("tab:blue", "tab:red")):
        ax.plot(c["line_v"], c["exact"], "-", color=col, lw=1.5, label=f"{name}: exact solver")
        ax.plot(c["line_v"], c["theory"], ":", color=col, lw=1.2,
                label=r"  eq. 16b ($f_a$ neglected in contact)")
        ax.plot(c["v"], c["e"], color=col, label="  LAMMPS", **LAMMPS_STYLE)
    ax.axvline(d["v_fa"], color="0.5", lw=0.8, ls="--")
    ax.text(d["v_fa"] * 1.1, 0.05, r"$v_f^a$", color="0.3")
    ax.set_xscale("log")
    ax.set_xlabel(r"$v_i^\infty$ (m/s)")
    ax.set_ylabel("e")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(r"Fig. 5: jump-in adhesion $f_a$ = 5e-7 N")
    ax.legend(fontsize=8, loc="center right")
    return _save(fig, path)


def fig6(d, path="fig6.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    for (fa, c), col in zip(d["curves"].items(), COLORS):
        lab = f"$f_a$ = {fa:g} N"
        ax.plot(c["line_v"], c["exact"], "-", color=col, lw=1.4, label=lab)
        ax.plot(c["line_v"], c["theory"], ":", color=col, lw=1.0)
        ax.plot(c["v"], c["e"], color=col, **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$v_i^\infty$ (m/s)")
    ax.set_ylabel("e")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Fig. 6: solid exact solver, dotted eq. 16b, circles LAMMPS")
    ax.legend(fontsize=8)
    return _save(fig, path)


def fig7(d, path="fig7.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    _window(ax, d["window"])
    x, y = d["line_chi"], d["e_line"]
    ax.plot(x[x < 1], y[x < 1], "-", color="tab:red", lw=2.4, label=r"eq. 27 ($\chi$ < 1)")
    ax.plot(x[x >= 1], y[x >= 1], "--", color="tab:blue", lw=1.8, label=r"eq. 28 ($\chi$ > 1)")
    lo = d["low_chi"]
    ax.plot(x[lo > 0], lo[lo > 0], "k-", lw=0.8, label=r"low $\chi$: $1 - \eta\chi/2$")
    ax.plot(d["chi"], d["e"], color="k", label="LAMMPS", **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\chi = v_i/v_p$")
    ax.set_ylabel(r"$e_n$")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(rf"Fig. 7: $\eta$ = {d['eta']:g}, $\beta$ = {d['beta']:g}")
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, path)


def fig8(d, path="fig8.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    for (phi, c), col in zip(d["curves"].items(), ("tab:blue", "tab:cyan", "tab:green", "tab:red")):
        ax.plot(c["line_chi"], c["e_line"], "-" if phi == 0.05 else "--", color=col, lw=1.5,
                label=rf"$\phi_f$ = {phi:g}, $k_p$ = {c['kp']:.4g} N/m")
        ax.plot(c["chi"], c["e"], color=col, **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\chi = v_i / v_p(\phi_f = 0.05)$")
    ax.set_ylabel(r"$e_n$")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Fig. 8: kp re-tuned by appendix B (circles LAMMPS)")
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, path)


def fig9(d, path="fig9.png"):
    fig, ax = _figure(2, 2, size=(10.0, 8.0))
    p, a12, dp = d["params"], d["a12"], d["delta_p"]
    fs = p.k1 * dp
    for axis, lp in zip(ax.flat, d["loops"]):
        lam, ex = lp["lammps"], lp["exact"]
        m = ex["delta"] > 0
        axis.plot(ex["delta"][m] / dp, ex["fn"][m] / fs, "k-", lw=1.3, label="exact solver")
        m = lam["delta"] > 0
        x, y = lam["delta"][m] / dp, lam["fn"][m] / fs
        k = _along(x, y, 90)
        axis.plot(x[k], y[k], "o", color="tab:red", mfc="none", ms=4, label="LAMMPS")
        _branch_lines(axis, p, a12, float(np.max(lam["delta"])) / dp)
        axis.axhline(0.0, color="0.7", lw=0.6)
        axis.set_title(rf"$\chi$ = {lp['chi']:g}")
        axis.set_xlabel(r"$\delta / \delta_p$")
        axis.set_ylabel(r"$f / (k_1 \delta_p)$")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle(r"Fig. 9: force-overlap loops ($\eta$ = 4, $\beta$ = 1)")
    return _save(fig, path)


def fig16(d, path="fig16.png"):
    fig, ax = _figure(2, 2, size=(10.0, 8.0))
    for row, lp in enumerate(d["loops"]):
        lam, ex = lp["lammps"], lp["exact"]
        e0 = lam["ke"][0]
        step = max(1, lam["t"].size // 100)
        for col, (key, name) in enumerate((("pe_plastic", "plastic potential"),
                                           ("pe", "available potential"))):
            axis = ax[row, col]
            axis.plot(ex["t"] * 1e3, ex["ke"] / e0, "-", color="tab:red", lw=1.3,
                      label="kinetic (exact)")
            axis.plot(ex["t"] * 1e3, ex[key] / e0, "-", color="tab:blue", lw=1.3,
                      label=f"{name} (exact)")
            axis.plot(lam["t"][::step] * 1e3, lam["ke"][::step] / e0, "o", color="tab:red",
                      mfc="none", ms=3.5, label="LAMMPS")
            axis.plot(lam["t"][::step] * 1e3, lam[key][::step] / e0, "o", color="tab:blue",
                      mfc="none", ms=3.5)
            axis.axhline(0.0, color="0.7", lw=0.6)
            axis.set_title(rf"$\chi$ = {lp['chi']:g}: {name}")
            axis.set_xlabel("t (ms)")
            axis.set_ylabel(r"$E / E_{kin,0}$")
            axis.legend(fontsize=8)
    fig.suptitle("Fig. 16: energies during a collision")
    return _save(fig, path)


def fig10(d, path="fig10.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(d["line_chi"], d["paper"], "k-", lw=1.5, label="eqs. 33, 37")
    ax.plot(d["chi"], d["delta_c"], color="tab:red", label="LAMMPS", **LAMMPS_STYLE)
    ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
    ax.axhline(d["max_overlap"], color="0.6", lw=0.8, ls="--", label="eq. 38 maximum")
    ax.set_xlabel(r"$\chi = v_i/v_p$")
    ax.set_ylabel(r"$\delta_c / \delta_p$")
    ax.set_title(r"Fig. 10: sticking overlap ($\eta$ = 4, $\beta$ = 1)")
    ax.legend(fontsize=9)
    return _save(fig, path)


def fig11(d, path="fig11.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    for (label, c), col in zip(d["curves"].items(), ("tab:red", "tab:green", "tab:blue")):
        tex = "$" + label.replace("beta*", r"\beta^*").replace("beta ", r"\beta ") + "$"
        ax.plot(c["line_chi"], c["e_line"], "-", color=col, lw=1.5,
                label=rf"{tex} ($\beta$ = {c['beta']:.3g})")
        ax.plot(c["chi"], c["e"], color=col, **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\chi = v_i/v_p$")
    ax.set_ylabel(r"$e_n$")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(rf"Fig. 11: $\eta$ = 4, $\beta^*$ = {d['beta_star']:.3g} (circles LAMMPS)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def fig12(d, path="fig12.png"):
    fig, ax = _figure(3, 2, size=(10.0, 11.0))
    for r, row in enumerate(d["rows"]):
        for gamma, col in ((0.0, "tab:blue"), (5e-3, "tab:red")):
            run = row["runs"][gamma]
            lam, ex, p = run["lammps"], run["exact"], run["params"]
            dp = lam["delta_p"]
            fs = p.k1 * dp
            lab = rf"$\gamma_n$ = {gamma:g}"
            a, b = ax[r, 0], ax[r, 1]
            m = ex["delta"] > 0
            a.plot(ex["delta"][m] / dp, ex["fn"][m] / fs, "-", color=col, lw=1.2,
                   label=f"{lab} exact")
            step = max(1, lam["t"].size // 120)
            m = lam["delta"] > 0
            x, y = lam["delta"][m] / dp, lam["fn"][m] / fs
            k = _along(x, y, 70)
            a.plot(x[k], y[k], "o", color=col, mfc="none", ms=3, label="LAMMPS")
            b.plot(ex["t"] * 1e3, ex["delta"] / dp, "-", color=col, lw=1.2, label=f"{lab} exact")
            b.plot(lam["t"][::step] * 1e3, lam["delta"][::step] / dp, "o", color=col,
                   mfc="none", ms=3, label="LAMMPS")
        ax[r, 0].set_title(rf"$\beta$ = {row['beta']:.3g}: force vs overlap")
        ax[r, 1].set_title(rf"$\beta$ = {row['beta']:.3g}: overlap vs time")
        ax[r, 0].set_xlabel(r"$\delta / \delta_p$")
        ax[r, 0].set_ylabel(r"$f / (k_1 \delta_p)$")
        ax[r, 1].set_xlabel("t (ms)")
        ax[r, 1].set_ylabel(r"$\delta / \delta_p$")
        ax[r, 1].axhline(0.0, color="0.7", lw=0.6)
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].legend(fontsize=7)
    fig.suptitle(r"Fig. 12: $\chi$ = 1, $\eta$ = 4, with and without viscosity")
    return _save(fig, path)


def _loglog(ax, d, key_label, approx_label):
    for (key, c), col in zip(d["curves"].items(), COLORS):
        pos = c["e_line"] > 0
        ax.plot(c["line_chi"][pos], c["e_line"][pos], "-", color=col, lw=1.5,
                label=key_label(key, c))
        ap = c["approx"] > 0
        ax.plot(c["line_chi"][ap], c["approx"][ap], ":", color=col, lw=1.3)
        ok = c["e"] > 0
        ax.plot(c["chi"][ok], c["e"][ok], color=col, **LAMMPS_STYLE)
    ax.plot([], [], "k:", label=approx_label)
    ax.plot([], [], color="k", label="LAMMPS", **LAMMPS_STYLE)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\chi = v_i/v_p$")
    ax.set_ylabel(r"$e_n$")


def fig13(d, path="fig13.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    _loglog(ax, d, lambda eta, c: rf"eq. 27, $\eta$ = {eta:g}", r"eq. 40: $(\eta\chi)^{-1/2}$")
    ax.set_yscale("log")
    ax.set_ylim(1e-2, 1.2)
    ax.set_title(r"Fig. 13: $\beta$ = 0")
    ax.legend(fontsize=8)
    return _save(fig, path)


def fig14(d, path="fig14.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    _loglog(ax, d, lambda b, c: rf"eq. 27, $\beta$ = {b:g}", r"eq. 41: $\sqrt{1/(\eta\chi) - \beta}$")
    x = d["line_chi"]
    ax.plot(x, 0.25 * x ** -0.25, "k-", lw=0.8, label=r"$\propto \chi^{-1/4}$")
    hi = x[x >= 0.03]
    ax.plot(hi, 0.13 * hi ** -0.5, "m-", lw=0.8, label=r"$\propto \chi^{-1/2}$")
    ax.set_yscale("log")
    ax.set_ylim(1e-2, 1.2)
    ax.set_title(rf"Fig. 14: $\eta$ = {d['eta']:g}")
    ax.legend(fontsize=8)
    return _save(fig, path)


def fig15(d, path="fig15.png"):
    fig, ax = _figure()
    ax = ax[0, 0]
    _loglog(ax, d, lambda u, c: f"{u} unloading (eq. {'27' if u == 'linear' else '27 with 42'})",
            r"eqs. 40/43: $\chi^{-1/2}$, $\chi^{-1/4}$")
    ax.set_ylim(0.0, 1.02)
    ax.set_title(r"Fig. 15: $\eta$ = 50, $\beta$ = 0")
    ax.legend(fontsize=8)
    return _save(fig, path)


#: figure number -> plot function(data, path)
PLOTS = {5: fig5, 6: fig6, 7: fig7, 8: fig8, 9: fig9, 10: fig10, 11: fig11, 12: fig12,
         13: fig13, 14: fig14, 15: fig15, 16: fig16}
