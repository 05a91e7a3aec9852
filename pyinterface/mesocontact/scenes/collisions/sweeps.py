"""Impact sweeps: restitution against chi or impact velocity, and single trajectories.

Every function here runs collisions (through :func:`mesocontact.impact`, or
for fixed-length trajectories directly through the two-grain drivers) and
returns plain numpy arrays in dicts; the paper's figures 5-16 are built from
them in :mod:`mesocontact.scenes.paper`, deposition on a substrate grain in
:mod:`mesocontact.scenes.substrate`; plotting lives in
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

from ... import theory
from ...params import (REFERENCE_DENSITY, REFERENCE_RADIUS, Params, reduced_mass, reduced_radius,
                     sphere_mass)
from ...timestep import check_time_step, warn_once
from .impacts import impact, impact_geometry, impact_setup

__all__ = [
    "Grains", "DEFAULT_STEPS_PER_TC", "time_step", "velocity_for_chi", "chi_for_velocity",
    "demo_chis", "restitution_sweep", "exact_sweep", "theory_sweep", "demo", "trajectory",
    "plastic_energy", "first_outward_stop", "ADHESIVE_STEPS_PER_TC",
]

#: dt = t_c(kp) / DEFAULT_STEPS_PER_TC. 100 keeps |e - eq. 27/28| below 2e-3 for the
#: reference set everywhere outside the immediate edges of the sticking window
#: (measured by the ``demo``; the error is O(dt^2), about 1e-4 at this N).
DEFAULT_STEPS_PER_TC = 100
#: With non-contact adhesion the force jumps at contact (jump-in, docs/model.md sec. 5):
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
    """What collides in a head-on impact: two grains, or a grain and a plane wall (SI in
    the examples).

    ``radius2``/``density2`` default to grain 1; ``frozen`` holds grain 2 fixed
    (a substrate grain), then mr = m1; ``wall`` replaces grain 2 by a plane wall
    of infinite mass (docs/model.md sec. 11: mr = m1, a12 = 2 a1), and then
    ``radius2``, ``density2`` and ``frozen`` must be left out.
    """

    radius: float = REFERENCE_RADIUS
    density: float = REFERENCE_DENSITY
    radius2: float | None = None
    density2: float | None = None
    frozen: bool = False
    wall: bool = False

    def __post_init__(self):
        impact_geometry(self.radius, self.density, self.radius2, self.density2,
                        frozen=self.frozen, wall=self.wall)   # raises for a wall with grain 2

    @property
    def r2(self) -> float:
        """Radius of the partner (inf for a wall)."""
        if self.wall:
            return math.inf
        return self.radius if self.radius2 is None else self.radius2

    @property
    def rho2(self) -> float:
        return self.density if self.density2 is None else self.density2

    @property
    def m1(self) -> float:
        return sphere_mass(self.radius, self.density)

    @property
    def m2(self) -> float:
        """Mass of the partner (inf for a wall)."""
        return math.inf if self.wall else sphere_mass(self.r2, self.rho2)

    @property
    def mr(self) -> float:
        """Reduced mass (m1 when grain 2 is frozen or a wall)."""
        return reduced_mass(self.m1, math.inf if self.frozen or self.wall else self.m2)

    @property
    def a12(self) -> float:
        """Reduced radius 2 a1 a2 / (a1 + a2) (2 a1 on a wall)."""
        return reduced_radius(self.radius, self.r2)

    @property
    def partner(self) -> str:
        """What grain 1 hits, as :attr:`mesocontact.ImpactResult.partner`."""
        return "wall" if self.wall else "frozen grain" if self.frozen else "grain"

    def impact_kwargs(self) -> dict:
        if self.wall:
            return dict(radius=self.radius, density=self.density, wall=True)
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
    grains = grains or Grains()
    _, velocity = _chi_and_velocity(params, grains, chi, velocity)
    step = None if engine == "exact" else time_step(params, grains, dt=dt, steps_per_tc=steps_per_tc)
    n = velocity.size
    out = {k: np.empty(n) for k in ("chi", "e", "e_n", "dmax")}
    out["stuck"] = np.zeros(n, dtype=bool)
    it = _progress(range(n), total=n, desc=desc or f"impacts ({engine})", progress=progress)
    with warn_once():     # checked before the first impact, warned about once
        if step is not None and n:     # the contact does not depend on the speed
            setup = impact_setup(params, velocity=float(velocity[0]), dt=step,
                                 **grains.impact_kwargs())
            check_time_step(step, setup.contacts(), where="restitution_sweep")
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
    from ...engines.exact import collide  # noqa: PLC0415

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
        docs/model.md sec. 7, i.e. the paper's "available" energy of Fig. 16b,d),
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
        from ...engines.exact import collide  # noqa: PLC0415

        c = collide(params, a12, mr, velocity, record=True)
        t_hi = min(duration, c.t_end)
        t = np.linspace(0.0, t_hi, samples)
        delta, vn, fn = c.sample(t)
        ke, pe = c.energy(t)
        step = None
        t_sep = next((ev[0] for ev in c.events if ev[1] == "separation"), math.inf)
    else:
        from ...engines.runners import impact_runner  # noqa: PLC0415

        step = time_step(params, grains, dt=dt, steps_per_tc=steps_per_tc)
        setup = impact_setup(params, velocity=velocity, dt=step, **grains.impact_kwargs())
        with warn_once():     # the engine checks again: one warning per call
            check_time_step(step, setup.contacts(), where="trajectory")
            runner = impact_runner(engine, setup)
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
    non-contact adhesion potential (docs/model.md sec. 7) is added as in ``pe``.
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
