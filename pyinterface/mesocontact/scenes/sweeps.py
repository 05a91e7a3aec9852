"""Impact sweeps: restitution against chi or impact velocity, and the data of the
paper's figures 5-16 (Singh, Magnanimo & Luding, "Mesoscale contact models for
sticky particles").

Every function here runs collisions (through :func:`mesocontact.impact`, or
for fixed-length trajectories directly through the two-grain drivers) and
returns plain numpy arrays in dicts; plotting lives in
:mod:`mesocontact.plots.impacts`, the command line in :mod:`mesocontact.cli.impacts`.

Conventions
-----------
- ``chi = v_i / v_p`` (eq. 25c) with v_i the relative speed at first contact
  and ``v_p = sqrt(k1/mr) delta_p`` (eq. 13).
- Time steps are given as ``steps_per_tc``: ``dt = t_c(kp) / steps_per_tc``
  with ``t_c(kp) = pi / omega(kp)`` the contact time of the stiffest branch
  (eq. 4, :meth:`Params.contact_time`).
- "Theory" means the closed forms of :mod:`mesocontact.theory` (valid for
  gamma_n = 0 and fa -> 0); "exact" means the event-driven solver
  :func:`mesocontact.engines.exact.collide` (any damping and adhesion, no time step),
  used as the reference line where the closed forms' assumptions fail.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import theory
from ..params import (REFERENCE_DENSITY, REFERENCE_RADIUS, Params, reduced_mass, reduced_radius,
                     sphere_mass)

__all__ = [
    "Grains", "DEFAULT_STEPS_PER_TC", "time_step", "velocity_for_chi", "chi_for_velocity",
    "demo_chis", "restitution_sweep", "exact_sweep", "theory_sweep", "demo", "trajectory",
    "plastic_energy", "first_outward_stop", "substrate", "sticking_intervals", "FIGURES",
    "figure_data",
]

#: dt = t_c(kp) / DEFAULT_STEPS_PER_TC. 100 keeps |e - eq. 27/28| below 2e-3 for the
#: reference set everywhere outside the immediate edges of the sticking window
#: (measured by the ``demo``; the error is O(dt^2), about 1e-4 at this N).
DEFAULT_STEPS_PER_TC = 100
#: With non-contact adhesion the force jumps at contact (jump-in, model.md sec. 5):
#: the error is O(dt), so adhesive sweeps use a finer step.
ADHESIVE_STEPS_PER_TC = 400


def _progress(iterable, *, total, desc, progress):
    """tqdm over ``iterable`` when ``progress`` and the loop is more than a few items."""
    if progress and total > 3:
        from tqdm import tqdm  # noqa: PLC0415

        return tqdm(iterable, total=total, desc=desc, leave=False, unit="impact")
    return iterable


# ------------------------------------------------------------------ grains
@dataclass(frozen=True)
class Grains:
    """The two grains of a head-on impact (SI in the examples).

    ``radius2``/``density2`` default to grain 1; ``frozen`` holds grain 2 fixed
    (a substrate grain), then mr = m1.
    """

    radius: float = REFERENCE_RADIUS
    density: float = REFERENCE_DENSITY
    radius2: float | None = None
    density2: float | None = None
    frozen: bool = False

    @property
    def r2(self) -> float:
        return self.radius if self.radius2 is None else self.radius2

    @property
    def rho2(self) -> float:
        return self.density if self.density2 is None else self.density2

    @property
    def m1(self) -> float:
        return sphere_mass(self.radius, self.density)

    @property
    def m2(self) -> float:
        return sphere_mass(self.r2, self.rho2)

    @property
    def mr(self) -> float:
        """Reduced mass (m1 when grain 2 is frozen)."""
        return reduced_mass(self.m1, math.inf if self.frozen else self.m2)

    @property
    def a12(self) -> float:
        """Reduced radius 2 a1 a2 / (a1 + a2)."""
        return reduced_radius(self.radius, self.r2)

    def impact_kwargs(self) -> dict:
        return dict(radius=self.radius, density=self.density, radius2=self.radius2,
                    density2=self.density2, frozen=self.frozen)


# ------------------------------------------------------- units conversions
def time_step(params: Params, grains: Grains, *, dt=None, steps_per_tc=None) -> float:
    """``dt`` if given, else ``t_c(kp) / steps_per_tc`` (default DEFAULT_STEPS_PER_TC).

    ``t_c(kp) = pi sqrt(mr/kp)``, the undamped contact time of the stiffest branch
    (eq. 4), capped with damping by ``pi mr / gamma_n`` as in
    :meth:`Params.recommended_dt` (explicit Verlet needs dt < 2 mr / gamma_n).
    """
    if dt is not None:
        dt = float(dt)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt ({dt!r}) must be a finite time step > 0")
        return dt
    n = DEFAULT_STEPS_PER_TC if steps_per_tc is None else float(steps_per_tc)
    if not (n > 0 and math.isfinite(n)):
        raise ValueError(f"steps_per_tc ({steps_per_tc!r}) must be a finite number > 0")
    tc = math.pi * math.sqrt(grains.mr / params.kp)
    if params.damping > 0.0:
        tc = min(tc, math.pi * grains.mr / params.damping)
    return tc / n


def _u0(params: Params, mr: float) -> float:
    """-2 U(0)/mr: the kinetic energy (per mr/2) gained on the reversible ramp."""
    if params.adhesion != "reversible":
        return 0.0
    return params.fa**2 / (params.kca * mr)


def velocity_for_chi(params: Params, grains: Grains, chi):
    """Approach speed at infinity v_i^inf giving ``chi`` at first contact.

    With reversible adhesion the pair speeds up on the ramp (eq. 17b):
    ``v_i^2 = v_inf^2 + fa^2/(kca mr)``; chi below that pull-in floor raises.
    """
    if params.elastic:
        raise ValueError("chi = v_i/v_p is undefined for kp == k1 (v_p is infinite); "
                         "give velocities instead")
    vi = np.asarray(chi, dtype=float) * params.v_p(grains.mr, grains.a12)
    v2 = vi * vi - _u0(params, grains.mr)
    if np.any(v2 <= 0.0):
        raise ValueError(f"chi ({chi!r}) too small: reversible adhesion alone accelerates "
                         f"the pair to v_i = {math.sqrt(_u0(params, grains.mr)):g}")
    v = np.sqrt(v2)
    return float(v) if np.ndim(chi) == 0 else v


def chi_for_velocity(params: Params, grains: Grains, velocity):
    """chi = v_i / v_p at first contact for approach speed ``velocity`` (NaN if kp == k1)."""
    v = np.asarray(velocity, dtype=float)
    if params.elastic:
        chi = np.full(v.shape, np.nan)
    else:
        chi = np.sqrt(v * v + _u0(params, grains.mr)) / params.v_p(grains.mr, grains.a12)
    return float(chi) if np.ndim(velocity) == 0 else chi



def _chi_and_velocity(params, grains, chi, velocity):
    """Exactly one of chi (eq. 13) or the impact velocity, as 1-d arrays of both."""
    if (chi is None) == (velocity is None):
        raise ValueError("give exactly one of chi or velocity")
    if chi is not None:
        chi = np.atleast_1d(np.asarray(chi, dtype=float))
        return chi, np.atleast_1d(velocity_for_chi(params, grains, chi))
    velocity = np.atleast_1d(np.asarray(velocity, dtype=float))
    return np.atleast_1d(chi_for_velocity(params, grains, velocity)), velocity

def demo_chis(params: Params, n: int = 22, lo: float = 0.05, hi: float = 10.0, inside: int = 3):
    """``n`` chi in [lo, hi], log-spaced on each side of the sticking window, with
    ``inside`` of them spread geometrically through the window's interior.

    The window [chi_c1, chi_c2] is that of eqs. 31, 35. Without a window (or if
    it is not inside [lo, hi]) this is plain ``geomspace(lo, hi, n)``.
    """
    c1, c2 = theory.sticking_window(params.eta, params.beta, params.unloading)
    if not (np.isfinite(c1) and c2 > c1 and lo < c1 and c2 < hi) or inside <= 0 or n < inside + 2:
        return np.geomspace(lo, hi, n)
    n_out = n - inside
    wl, wh = math.log(c1 / lo), math.log(hi / c2)
    n_lo = min(max(1, round(n_out * wl / (wl + wh))), n_out - 1)
    n_hi = n_out - n_lo
    # half a log step from each window edge, so the steep rise at the edges shows
    below = lo * (c1 / lo) ** (np.arange(n_lo) / (n_lo - 0.5))
    above = c2 * (hi / c2) ** ((np.arange(1, n_hi + 1) - 0.5) / (n_hi - 0.5))
    win = np.geomspace(c1, c2, inside + 2)[1:-1]
    return np.concatenate([below, win, above])


# --------------------------------------------------------------- sweeps
def restitution_sweep(params: Params, grains: Grains | None = None, *, chi=None, velocity=None,
                      engine: str = "lammps", dt=None, steps_per_tc=None, progress=False,
                      desc: str | None = None) -> dict:
    """Run one impact per chi (or per approach speed) with ``engine``.

    Returns
    -------
    dict of ndarray
        ``chi``, ``velocity`` (v_i^inf), ``e`` (eq. 16a), ``e_n``, ``stuck``,
        ``dmax``; plus ``dt`` (None for the exact engine) and ``engine``.
    """
    from .impacts import impact  # noqa: PLC0415

    grains = grains or Grains()
    _, velocity = _chi_and_velocity(params, grains, chi, velocity)
    step = None if engine == "exact" else time_step(params, grains, dt=dt, steps_per_tc=steps_per_tc)
    n = velocity.size
    out = {k: np.empty(n) for k in ("chi", "e", "e_n", "dmax")}
    out["stuck"] = np.zeros(n, dtype=bool)
    it = _progress(range(n), total=n, desc=desc or f"impacts ({engine})", progress=progress)
    for i in it:
        r = impact(params, velocity=float(velocity[i]), engine=engine, dt=step,
                   **grains.impact_kwargs())
        out["chi"][i], out["e"][i], out["e_n"][i], out["dmax"][i] = r.chi, r.e, r.e_n, r.dmax
        out["stuck"][i] = r.stuck
    if chi is not None:
        out["chi"] = chi
    if params.elastic:
        out["chi"] = np.full(n, np.nan)
    out["velocity"] = velocity
    out["dt"] = step
    out["engine"] = engine
    return out


def exact_sweep(params: Params, grains: Grains | None = None, *, chi=None, velocity=None,
                progress=False, desc=None) -> dict:
    """The exact solver over chi or velocity (no time step): the reference line where
    the closed forms do not apply (damping, finite fa inside the contact).

    Returns ``chi``, ``velocity``, ``e``, ``e_n``, ``stuck``, ``dmax``, ``delta_c``
    (NaN where the pair separates).
    """
    from ..engines.exact import collide  # noqa: PLC0415

    grains = grains or Grains()
    chi, velocity = _chi_and_velocity(params, grains, chi, velocity)
    n = velocity.size
    out = {k: np.full(n, np.nan) for k in ("e", "e_n", "dmax", "delta_c")}
    out["stuck"] = np.zeros(n, dtype=bool)
    for i in _progress(range(n), total=n, desc=desc or "exact solver", progress=progress):
        c = collide(params, grains.a12, grains.mr, float(velocity[i]))
        out["e"][i], out["e_n"][i], out["dmax"][i] = c.e, c.e_n, c.dmax
        out["stuck"][i] = bool(c.stuck)
        if c.delta_c is not None:
            out["delta_c"][i] = c.delta_c
    out["chi"], out["velocity"] = chi, velocity
    return out


def theory_sweep(params: Params, grains: Grains | None = None, *, chi=None, velocity=None) -> dict:
    """Closed forms over chi or velocity: ``e_n`` (eqs. 27-29, 42) and ``e``
    (eq. 16b, :func:`theory.restitution_total`, which neglects fa inside the
    contact). NaN where they do not apply (damping with kp > k1).
    """
    grains = grains or Grains()
    chi, velocity = _chi_and_velocity(params, grains, chi, velocity)
    if params.damping > 0.0 and not params.elastic:
        nan = np.full(velocity.shape, np.nan)
        return dict(chi=chi, velocity=velocity, e=nan, e_n=nan.copy())
    if params.elastic:
        e_n = np.full(velocity.shape, theory.restitution_lsd(params.k1, params.damping, grains.mr))
    else:
        e_n = theory.restitution(params.eta, params.beta, chi, params.unloading)
    e = theory.restitution_total(params, grains.a12, grains.mr, velocity)
    return dict(chi=chi, velocity=velocity, e=np.asarray(e, dtype=float), e_n=np.asarray(e_n))


# ------------------------------------------------------------------ demo
def demo(n: int = 22, *, steps_per_tc=None, engine="lammps", progress=False, lo=0.05, hi=10.0):
    """The README's main job: reference set, ``n`` impacts over chi, vs eqs. 27/28.

    Returns a dict with ``chi``, ``e`` (engine), ``e_theory``, ``diff``
    (engine minus theory), ``window`` (chi_c1, chi_c2), ``dt``,
    ``steps_per_tc``, ``seconds`` (wall time of the impacts), ``line_chi`` /
    ``line_e`` (a dense theory curve), ``max_abs_diff``.
    """
    p = Params.reference()
    g = Grains()
    chis = demo_chis(p, n, lo, hi)
    t0 = time.perf_counter()
    s = restitution_sweep(p, g, chi=chis, engine=engine, steps_per_tc=steps_per_tc,
                          progress=progress, desc=f"demo impacts ({engine})")
    seconds = time.perf_counter() - t0
    th = theory.restitution(p.eta, p.beta, chis)
    line = np.geomspace(lo * 0.8, hi * 1.25, 600)
    c1, c2 = theory.chi_c1(p.eta, p.beta), theory.chi_c2(p.eta, p.beta)
    line = np.unique(np.concatenate([line, [c1, c2]]))
    diff = s["e"] - th
    return dict(chi=chis, e=s["e"], e_theory=th, diff=diff, stuck=s["stuck"],
                window=(c1, c2), dt=s["dt"],
                steps_per_tc=DEFAULT_STEPS_PER_TC if steps_per_tc is None else steps_per_tc,
                seconds=seconds, line_chi=line,
                line_e=theory.restitution(p.eta, p.beta, line),
                max_abs_diff=float(np.max(np.abs(diff))), engine=engine, params=p, grains=g)


# ---------------------------------------------------------- trajectories
def trajectory(params: Params, grains: Grains | None = None, velocity=None, *, chi=None,
               engine="lammps", dt=None, steps_per_tc=None, duration=None, samples=3000) -> dict:
    """One collision followed for a fixed ``duration`` (default 2.5 t_c(k1)).

    Unlike :func:`mesocontact.impact` this does not stop when the outcome is
    known, so a sticking pair's k2 oscillation (or its viscous decay) is in
    the record. Time 0 is when the pair enters the interaction range (contact
    without reversible adhesion), the same origin for all engines.

    Returns
    -------
    dict of ndarray
        ``t``, ``delta``, ``vn`` (d delta/dt), ``fn`` (normal force, > 0
        repulsive), ``ke`` = mr vn^2 / 2, ``pe`` (the recoverable energy of
        model.md sec. 7, i.e. the paper's "available" energy of Fig. 16b,d),
        ``pe_plastic`` (the paper's Fig. 16a,c energy, see
        :func:`plastic_energy`); and ``chi``, ``velocity``, ``dt``, ``engine``,
        ``t_separation`` (end of the first contact, inf if none), ``delta_p``, ``mr``.
    """
    grains = grains or Grains()
    if (chi is None) == (velocity is None):
        raise ValueError("give exactly one of chi or velocity")
    if chi is not None:
        velocity = velocity_for_chi(params, grains, chi)
    velocity = float(velocity)
    mr, a12 = grains.mr, grains.a12
    tc1 = params.contact_time(mr, "k1")
    if not math.isfinite(tc1):
        tc1 = math.pi * math.sqrt(mr / params.k1)
    duration = 2.5 * tc1 if duration is None else float(duration)
    if engine == "exact":
        from ..engines.exact import collide  # noqa: PLC0415

        c = collide(params, a12, mr, velocity, record=True)
        t_hi = min(duration, c.t_end)
        t = np.linspace(0.0, t_hi, samples)
        delta, vn, fn = c.sample(t)
        ke, pe = c.energy(t)
        step = None
        t_sep = next((ev[0] for ev in c.events if ev[1] == "separation"), math.inf)
    else:
        from ..engines.lammps import LammpsTwoGrain, TwoGrainSetup  # noqa: PLC0415

        step = time_step(params, grains, dt=dt, steps_per_tc=steps_per_tc)
        setup = TwoGrainSetup(params, grains.radius, grains.r2, grains.m1, grains.m2, velocity,
                              step, frozen2=grains.frozen)
        if engine == "lammps":
            runner = LammpsTwoGrain(setup)
        elif engine == "reference":
            from ..engines.reference import _ReferenceTwoGrain  # noqa: PLC0415

            runner = _ReferenceTwoGrain(setup)
        else:
            raise ValueError(f"engine ({engine!r}) must be 'lammps', 'reference' or 'exact'")
        try:
            rows = runner.advance(int(math.ceil(duration / step)) + 1)
        finally:
            runner.close()
        # the run starts one step of travel outside the range: shift t so 0 is entry
        t = step * np.arange(rows.shape[0])
        delta, vn, fn, pe = rows.T
        ke = 0.5 * mr * vn * vn
        touched = np.flatnonzero(delta > 0.0)
        out_ = np.flatnonzero((delta <= 0.0) & (vn < 0.0))
        out_ = out_[out_ > touched[0]] if touched.size else out_[:0]
        t_sep = float(t[out_[0]]) if out_.size else math.inf
    delta, vn, fn, pe, ke = (np.asarray(x, dtype=float) for x in (delta, vn, fn, pe, ke))
    chi_v = chi_for_velocity(params, grains, velocity)
    return dict(t=t, delta=delta, vn=vn, fn=fn, ke=ke, pe=pe,
                pe_plastic=plastic_energy(params, a12, delta, vn, fn, pe),
                chi=chi_v, velocity=velocity, dt=step, engine=engine, t_separation=t_sep,
                delta_p=params.delta_p(a12), mr=mr)


def plastic_energy(params: Params, a12, delta, vn, fn, pe):
    """The paper's Fig. 16(a,c) "irreversible, plastic potential" energy.

    On each branch of the force law it is the work stored along that branch
    from its own zero-force point: ``k1 delta^2/2`` on first loading,
    ``k2 (delta - delta0)^2/2`` (= the recoverable ``pe``) on un/re-loading and
    ``-kc delta^2/2`` on the tensile branch, so it drops at dmax (k1 -> k2) and
    jumps negative at delta_min (k2 -> -kc), as the paper describes. Branches
    are recognised from the force itself (``fn = k1 delta`` while loading,
    ``fn = -kc delta`` on the tensile line while moving outward, to 1e-6 of
    k1 delta_p). The
    non-contact adhesion potential (model.md sec. 7) is added as in ``pe``.
    Loading beyond delta_p and damped collisions keep ``pe``.
    """
    delta, vn, fn, pe = (np.asarray(x, dtype=float) for x in (delta, vn, fn, pe))
    out = pe.copy()
    if params.damping > 0.0 or params.elastic:
        return out
    dp = params.delta_p(a12)
    tol = 1e-6 * params.k1 * dp
    if params.adhesion != "none":
        da, fa, kca = params.delta_a, params.fa, params.kca
        u0 = -fa * (0.0 - da) - 0.5 * kca * (0.0 - da * da)
        u_adh = np.where(delta > 0.0, u0 - fa * delta, 0.0)
        f_hys = fn + fa
    else:
        u_adh = np.zeros_like(delta)
        f_hys = fn
    contact = delta > 0.0
    loading = contact & (vn > 0.0) & (delta < dp) & (np.abs(f_hys - params.k1 * delta) <= tol)
    # on the tensile line and moving outward: a sticking pair's k2 oscillation touches the
    # line at its lower turning point (delta_min(dmax) = delta_c), which stays k2
    v_scale = 1e-3 * float(np.max(np.abs(vn))) if vn.size else 0.0
    tensile = (contact & ~loading & (vn < -v_scale)
               & (np.abs(f_hys + params.kc * delta) <= tol))
    out[loading] = 0.5 * params.k1 * delta[loading] ** 2 + u_adh[loading]
    out[tensile] = -0.5 * params.kc * delta[tensile] ** 2 + u_adh[tensile]
    return out


def first_outward_stop(t, delta, vn):
    """Overlap delta_c where a pair first stops while moving outward (eqs. 33, 37).

    The first sign change of vn from < 0 to >= 0 after first contact, with
    the extremum of delta interpolated (vn linear in t, delta' = vn).
    Returns ``(t_c, delta_c)``, NaN if the pair never stops in contact.
    """
    t, delta, vn = (np.asarray(x, dtype=float) for x in (t, delta, vn))
    touch = np.flatnonzero(delta > 0.0)
    if touch.size == 0:
        return math.nan, math.nan
    k0 = touch[0]
    d, v, tt = delta[k0:], vn[k0:], t[k0:]
    turn = np.flatnonzero((v[:-1] < 0.0) & (v[1:] >= 0.0)) + 1
    if turn.size == 0:
        return math.nan, math.nan
    k = turn[0]
    if d[k - 1] <= 0.0:
        return math.nan, math.nan
    h = tt[k] - tt[k - 1]
    tau = h * (-v[k - 1]) / (v[k] - v[k - 1])
    return tt[k - 1] + tau, d[k - 1] + 0.5 * v[k - 1] * tau


# -------------------------------------------------------------- substrate
def sticking_intervals(x, stuck):
    """Maximal runs of ``stuck`` as ``[(x_first, x_last), ...]`` over sorted ``x``."""
    x = np.asarray(x, dtype=float)
    s = np.asarray(stuck, dtype=bool)
    runs, start = [], None
    for i, flag in enumerate(s):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == s.size - 1):
            end = i if flag else i - 1
            runs.append((float(x[start]), float(x[end])))
            start = None
    return runs


def substrate(params: Params | None = None, *, radius=REFERENCE_RADIUS, density=REFERENCE_DENSITY,
              ratio=50.0, velocities=None, n=24, vmin=1e-6, vmax=2.0, engine="lammps",
              dt=None, steps_per_tc=None, progress=False, exact_points=300) -> dict:
    """A grain hitting a large frozen grain (cold spray): deposition vs impact velocity.

    ``params`` defaults to the reference set with jump-in adhesion fa = 5e-7 N
    (the paper's Fig. 5 material). The substrate grain has ``ratio`` times the
    radius and is frozen (mr = m1, a12 = 2 a ratio/(1 + ratio)).

    Two sticking regimes are expected: adhesion sticking below about
    v_f^a = fa/sqrt(mr kca) (eq. 20; the grain leaves contact too slowly to
    escape the non-contact range) and the plastic window chi_c1 <= chi <=
    chi_c2 (eqs. 31, 35) at high speed.

    Returns
    -------
    dict
        ``velocity``, ``e``, ``stuck``, ``chi`` (engine points); ``exact``
        (dense line: ``velocity``, ``e``, ``stuck``); ``v_fa`` (eq. 20),
        ``v_window`` (v at chi_c1, chi_c2), ``regimes`` (sticking intervals
        of the engine points), ``regimes_exact``, ``grains``, ``params``.
    """
    if params is None:
        params = Params.reference(adhesion="jumpin", fa=5e-7)
    g = Grains(radius, density, radius2=ratio * radius, frozen=True)
    if velocities is None:
        velocities = _substrate_velocities(params, g, n, vmin, vmax)
    velocities = np.sort(np.asarray(velocities, dtype=float))
    if steps_per_tc is None and dt is None:
        steps_per_tc = ADHESIVE_STEPS_PER_TC if params.adhesion != "none" else None
    s = restitution_sweep(params, g, velocity=velocities, engine=engine, dt=dt,
                          steps_per_tc=steps_per_tc, progress=progress,
                          desc=f"substrate impacts ({engine})")
    vline = np.unique(np.concatenate([np.geomspace(vmin, vmax, exact_points), velocities]))
    ex = exact_sweep(params, g, velocity=vline)
    v_fa = params.v_f_a(g.mr)
    v_win = (np.nan, np.nan)
    if not params.elastic:
        c1, c2 = theory.sticking_window(params.eta, params.beta, params.unloading)
        vp = params.v_p(g.mr, g.a12)
        v_win = (c1 * vp, c2 * vp)
    return dict(velocity=velocities, e=s["e"], e_n=s["e_n"], stuck=s["stuck"], chi=s["chi"],
                dt=s["dt"], exact=ex, v_fa=v_fa, v_window=v_win,
                regimes=sticking_intervals(velocities, s["stuck"]),
                regimes_exact=sticking_intervals(ex["velocity"], ex["stuck"]),
                grains=g, params=params, engine=engine)


def _substrate_velocities(params, g, n, vmin, vmax):
    """Log-spaced velocities plus a few inside each expected sticking regime."""
    v = list(np.geomspace(vmin, vmax, max(n - 4, 2)))
    v_fa = params.v_f_a(g.mr)
    if v_fa > vmin:
        v += [0.5 * v_fa]
    if not params.elastic:
        c1, c2 = theory.sticking_window(params.eta, params.beta, params.unloading)
        if np.isfinite(c1):
            vp = params.v_p(g.mr, g.a12)
            v += list(np.geomspace(c1 * vp, c2 * vp, 5)[1:-1])
    return np.unique(np.array(v))


# ========================================================== paper figures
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
    return FIGURES[number](quick=quick, steps_per_tc=steps_per_tc, progress=progress)
