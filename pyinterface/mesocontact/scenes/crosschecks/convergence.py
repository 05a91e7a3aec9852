"""Accuracy against run time: the time-step convergence of the two time steppers.

For one two-grain collision (a *case*), the restitution coefficient ``e``
(eq. 16a) is measured with the LAMMPS pair style and with the NumPy reference
engine at a sweep of time steps ``dt = t_c / N`` and compared with the exact
event-driven solution :func:`mesocontact.engines.exact.collide` (no time step, exact
to round-off). Here

    t_c = t_c(kp) = pi sqrt(mr / kp)

is the undamped contact time of the *stiffest* branch (eq. 4 with k = kp), the
same time scale as :meth:`Params.recommended_dt` (``t_c / 50``) and the
pair style's time-step warning (``dt > t_c / 20``). ``N`` runs from 10 to
10^4, log-spaced. For each engine the error ``|e - e_exact|`` and the wall
time of the whole :func:`mesocontact.impact` call are recorded, and the
observed order of convergence ``p`` (error ~ dt^p) is fitted by least squares
on log(error) against log(dt) over the asymptotic range (``N >= 30`` and
errors above the round-off floor).

Why the order is what it is
---------------------------
LAMMPS ``fix nve/sphere`` is velocity Verlet (docs/model.md sec. 8), second order
for forces that are smooth functions of the positions. The force law is only
piecewise smooth, and each non-smooth event costs one step a local error
that depends on where inside the step it happens (its *phase*):

* **Kinks** (the force is continuous, its slope in delta jumps by ``dk``):
  contact switching on at delta = 0 (0 -> k1), the plastic limit delta_p
  (k1 -> kp), the tensile limit delta_min (k2 -> -kc), leaving contact
  (-kc -> 0). The velocity update integrates the force by the trapezoidal
  rule; for a force with a kink at the fraction ``theta`` of a step that
  costs ``(dk/mr) vn theta (1 - theta) dt^2 / 2`` in velocity, an O(dt^2)
  local error. A collision has a bounded number of kinks, so the global
  error stays O(dt^2): **order 2**, but the error constant changes from one
  dt to the next with the phases, so the error is not a clean power law:
  it stays under a ``C dt^2`` envelope, changes sign, and dips by decades
  where contributions cancel. Turning points (loading -> k2 at dmax) cost
  nothing at this order because the speed vanishes there. Without
  adhesion, :func:`mesocontact.impact` starts the grains one step of travel
  apart, so contact begins on a step boundary and its kink costs nothing.
* **Jumps** (the force itself jumps by ``df``): jump-in adhesion (0 -> -fa
  at first contact), viscous damping at first touch and at separation
  (``gamma_n vn`` switches on and off at delta = 0). The trapezoidal rule
  then errs by ``df (theta - 1/2) dt`` in impulse: O(dt) local, hence
  **order 1** globally, with a sign that depends on the phase.
* **Damping** is moreover evaluated at the half-step velocity
  ``v_{n+1/2}`` (docs/model.md sec. 8), which lags ``v_{n+1}`` by ``dt a / 2``:
  an O(dt^2) local error in every step of the contact, i.e. O(dt) globally
  even where the force is smooth: **order 1**.

Cases (:data:`CASES`; the reference grains of docs/model.md sec. 9, radius
1.1 mm, density 2000 kg/m^3, two free grains):

==========  =============================================================  ========
name        parameters                                                      order
==========  =============================================================  ========
default     reference set (k1 100, kp 500, kc 100 N/m, phi_f 0.05), chi 0.34  2
damped      default + gamma_n = 5e-3 kg/s (paper's value)                    1
jumpin      default + adhesion jumpin fa = 1e-4 N, kca = kc                  1
limit       default at chi = 2 (beyond the plastic limit, kp branch)         2
sqrt        default with unloading sqrt at chi = 0.1 (below chi_c1 = 0.25)  2
==========  =============================================================  ========

(``fa`` for ``jumpin`` is 200 times the paper's 5e-7 N so that the O(dt)
jump error dominates the O(dt^2) kink errors over most of the sweep; with
the paper's value the crossover lies near N = 10^4. Even so the jump's
coefficient ``theta - 1/2`` changes sign with the phase, and below N ~ 100
the kinks still dominate, so the raw fit mixes orders: 1.3.)

Measured (8 steps per decade, N = 32 .. 10^4, fit ``p`` +- stderr through
every point, ``p_bound`` through the half-decade maxima, see
:func:`fit_order`; LAMMPS and reference give the same errors to round-off):
default 2.03 +- 0.19 / 2.11, damped 0.94 +- 0.13 / 0.99, jumpin
1.34 +- 0.21 / 1.11, limit 2.05 +- 0.09 / 2.08, sqrt 1.84 +- 0.12 / 1.87.
As bounds: default ``|e - e_exact| <= 0.6 (dt/t_c)^2``, damped
``<= 0.055 dt/t_c``, jumpin ``<= 0.017 dt/t_c``. The finest step
(N = 10^4) gives 4e-10 for the default case. Cost: the exact solver takes
0.5 ms per collision, LAMMPS 0.24 s at N = 10^3 (error 3e-7; ~0.1 ms per
step with the per-step output of the driver), the reference engine ~5x
that (benchmarks/convergence.md).

Command line: ``mesocontact convergence [--case NAME|all] [--plot] [--json]
[--max-n N] [--quick]`` (:mod:`mesocontact.cli.checks`); the plot:
:func:`mesocontact.plots.convergence.plot`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...params import (REFERENCE_DENSITY, REFERENCE_RADIUS, Params, reduced_mass, reduced_radius,
                     sphere_mass)
from ...timestep import warn_once

__all__ = ["Case", "CASES", "ENGINES", "EXPECTED_ORDER", "sweep_ns", "tc_stiff", "run_case",
           "fit_order", "convergence", "table"]

#: time-stepping engines compared against ``impact(engine="exact")``
ENGINES = ("lammps", "reference")
#: fit only dt <= t_c / FIT_MIN_N (the asymptotic range)
FIT_MIN_N = 30.0
#: errors below this (relative to e_exact, or absolute for e_exact = 0) are round-off
ROUND_OFF = 1e-12


@dataclass(frozen=True)
class Case:
    """One two-grain collision of the convergence study."""

    name: str
    params: Params
    chi: float                     # impact speed at contact over v_p (eq. 25c)
    order: int                     # the order the analysis above predicts
    why: str                       # one line: what limits the order
    radius: float = REFERENCE_RADIUS
    density: float = REFERENCE_DENSITY

    @property
    def mr(self) -> float:
        m = sphere_mass(self.radius, self.density)
        return reduced_mass(m, m)

    @property
    def a12(self) -> float:
        return reduced_radius(self.radius, self.radius)

    @property
    def velocity(self) -> float:
        """Approach speed at infinity for the case's chi (eq. 17 for pull-in)."""
        p, mr = self.params, self.mr
        v_i = self.chi * p.v_p(mr, self.a12)
        if p.adhesion == "reversible":   # v_i^2 = v_inf^2 + fa^2 / (kca mr)
            return math.sqrt(v_i**2 - p.fa**2 / (p.kca * mr))
        return v_i


_REF = Params.reference()
CASES = {
    c.name: c for c in (
        Case("default", _REF, 0.34, 2, "kinks only (contact on/off, k2 -> -kc)"),
        Case("damped", Params.reference(damping=5e-3), 0.34, 1,
             "damping: force jumps at delta = 0 and uses the half-step velocity"),
        Case("jumpin", Params.reference(adhesion="jumpin", fa=1e-4), 0.34, 1,
             "jump-in: the force jumps by -fa at first contact"),
        Case("limit", _REF, 2.0, 2, "kinks only (plus k1 -> kp at delta_p)"),
        Case("sqrt", Params.reference(unloading="sqrt"), 0.1, 2, "kinks only"),
    )
}
#: predicted order of convergence per case
EXPECTED_ORDER = {name: c.order for name, c in CASES.items()}


def tc_stiff(params: Params, mr: float) -> float:
    """The time scale of the sweep: t_c(kp) = pi sqrt(mr/kp), undamped (eq. 4)."""
    return math.pi * math.sqrt(mr / params.kp)


def sweep_ns(n_min: float = 10.0, n_max: float = 1e4, per_decade: int = 8) -> np.ndarray:
    """Log-spaced N (dt = t_c / N), ``per_decade`` points per decade, both ends included."""
    if not (n_max >= n_min > 0):
        raise ValueError(f"need 0 < n_min ({n_min}) <= n_max ({n_max})")
    k = max(1, int(round(per_decade * math.log10(n_max / n_min))))
    return np.geomspace(n_min, n_max, k + 1)


def _impact(case: Case, engine: str, dt: float | None):
    from ..collisions.impacts import impact  # noqa: PLC0415

    t0 = time.perf_counter()
    r = impact(case.params, case.radius, case.density, case.velocity, engine=engine, dt=dt)
    return r, time.perf_counter() - t0


def exact_solution(case: Case, repeat: int = 3):
    """``(e_exact, wall_s)``: the exact solver's answer and its best-of-``repeat`` cost."""
    _impact(case, "exact", None)              # warm-up (imports)
    best, e = math.inf, None
    for _ in range(repeat):
        r, w = _impact(case, "exact", None)
        best, e = min(best, w), r.e
    return e, best


def run_case(case: Case | str, ns=None, engines=ENGINES, progress: bool = False) -> dict:
    """Sweep the time step for one case.

    Parameters
    ----------
    case : Case or str
        A :class:`Case` or a key of :data:`CASES`.
    ns : array_like, optional
        Values of N (dt = t_c(kp) / N); default :func:`sweep_ns` (10 .. 10^4).
    engines : sequence of str
        Any of :data:`ENGINES`.
    progress : bool
        Show a tqdm progress bar (stderr).

    Returns
    -------
    dict
        ``rows``: list of ``{"engine", "case", "n", "dt_over_tc", "dt", "e",
        "error", "wall_s", "steps"}``; ``exact``: ``{"e", "wall_s"}``;
        ``order``: ``{engine: fit}`` (see :func:`fit_order`); ``tc``: t_c(kp)
        in seconds; ``case``: the name.
    """
    case = CASES[case] if isinstance(case, str) else case
    for eng in engines:
        if eng not in ENGINES:
            raise ValueError(f"engine ({eng!r}) must be one of {ENGINES}")
    ns = sweep_ns() if ns is None else np.asarray(ns, dtype=float)
    tc = tc_stiff(case.params, case.mr)
    e_exact, w_exact = exact_solution(case)
    jobs = [(eng, n) for n in ns for eng in engines]
    it = jobs
    if progress:
        from tqdm import tqdm  # noqa: PLC0415

        it = tqdm(jobs, desc=f"convergence {case.name}", unit="impact", leave=False)
    rows = []
    # dt above t_c/20 on purpose (N < 20): each such step is warned about once, not
    # once per engine and warm-up (docs/model.md sec. 14.4)
    with warn_once():
        for eng in engines:                       # warm-up: library loads, first instance
            _impact(case, eng, tc / 10.0)
        for eng, n in it:
            r, w = _impact(case, eng, tc / n)
            rows.append(dict(engine=eng, case=case.name, n=float(n), dt_over_tc=1.0 / float(n),
                             dt=tc / float(n), e=r.e, error=abs(r.e - e_exact), wall_s=w,
                             steps=r.steps))
    order = {eng: fit_order([r for r in rows if r["engine"] == eng], e_exact) for eng in engines}
    return dict(case=case.name, tc=tc, exact=dict(e=e_exact, wall_s=w_exact), rows=rows,
                order=order)


def fit_order(rows, e_exact: float = 1.0, min_n: float = FIT_MIN_N) -> dict:
    """Observed order of convergence: error ~ C dt^p, fitted on log-log.

    Two least-squares fits of log(error) against log(dt), both over the
    asymptotic range (rows with ``n >= min_n`` and ``error`` above the
    round-off floor ``ROUND_OFF * max(e_exact, 1e-3)``):

    * ``p`` (with ``stderr``): through every point. Honest but noisy: the
      error constant depends on where the kinks fall inside a step (module
      docstring), so single points scatter by a factor of a few about the
      power law and a few land near a cancellation.
    * ``p_bound``: through the largest error of each half decade of N
      (``bound_points`` of them), i.e. the slope of the envelope
      ``error <= C dt^p``, which is what "order p" promises. It needs a few
      points per half decade to mean anything (the default sweep has 4).

    ``p`` and ``p_bound`` are NaN with fewer than 3 points.
    """
    floor = ROUND_OFF * max(abs(e_exact), 1e-3)
    pts = sorted((r["n"], r["error"]) for r in rows if r["n"] >= min_n and r["error"] > floor)
    out = dict(p=math.nan, stderr=math.nan, npoints=len(pts), n_range=None,
               p_bound=math.nan, bound_points=0)
    if len(pts) < 3:
        return out
    n = np.array([q[0] for q in pts])
    err = np.array([q[1] for q in pts])
    p, se = _slope(-np.log(n), np.log(err))
    out.update(p=p, stderr=se, n_range=[float(n[0]), float(n[-1])])
    # envelope: the largest error in each half decade of N, counted down from the finest
    # (a bin with fewer than half the points of the fullest one, at the coarse
    # end of the range, is not an envelope and is left out)
    b = np.floor(2.0 * np.log10(n[-1] / n) + 1e-9)
    bins, counts = np.unique(b, return_counts=True)
    full = bins[counts >= 0.5 * counts.max()]
    top = [int(np.flatnonzero(b == k)[np.argmax(err[b == k])]) for k in full]
    out["bound_points"] = len(top)
    if len(top) >= 3:
        out["p_bound"] = _slope(-np.log(n[top]), np.log(err[top]))[0]
    return out


def _slope(x, y):
    """Least-squares slope of y against x and its standard error."""
    A = np.vstack([x, np.ones_like(x)]).T
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    resid = y - A @ coef
    dof = len(x) - 2
    sxx = float(((x - x.mean()) ** 2).sum())
    se = math.sqrt(float(resid @ resid) / dof / sxx) if dof > 0 else math.nan
    return float(coef[0]), se


def convergence(cases=("default",), ns=None, engines=ENGINES, progress=False) -> list[dict]:
    """:func:`run_case` for several cases (names or :class:`Case`)."""
    return [run_case(c, ns, engines, progress) for c in cases]


def table(result: dict) -> str:
    """The sweep of one case as a text table (N, dt/t_c, error and wall time per engine)."""
    engines = list(result["order"])
    by = {(r["engine"], r["n"]): r for r in result["rows"]}
    ns = sorted({r["n"] for r in result["rows"]})
    case = CASES.get(result["case"])
    head = (f"case {result['case']}: t_c = t_c(kp) = {result['tc']:.6g} s, "
            f"e_exact = {result['exact']['e']:.15g} (exact solver {1e3 * result['exact']['wall_s']:.2f} ms)")
    if case is not None:
        head += f"\n  predicted order {case.order}: {case.why}"
    cols = "".join(f"  {'err ' + e:>14s} {'wall ' + e:>15s}" for e in engines)
    lines = [head, f"{'N':>8s} {'dt/t_c':>10s}{cols}"]
    for n in ns:
        cells = ""
        for e in engines:
            r = by.get((e, n))
            cells += f"  {r['error']:14.3e} {r['wall_s']:14.3f}s" if r else " " * 32
        lines.append(f"{n:8.0f} {1.0 / n:10.3e}{cells}")
    for e, f in result["order"].items():
        rng = f["n_range"]
        rng = f"N {rng[0]:.0f}..{rng[1]:.0f}" if rng else "-"
        lines.append(f"fitted order {e:>9s}: p = {f['p']:.3f} +- {f['stderr']:.3f} "
                     f"({f['npoints']} points, {rng}); envelope p_bound = {f['p_bound']:.3f} "
                     f"({f['bound_points']} half decades)")
    return "\n".join(lines)
