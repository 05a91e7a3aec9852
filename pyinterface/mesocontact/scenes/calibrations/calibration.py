"""Calibration: contact parameters from a measured restitution curve.

The paper's closed forms say how the restitution coefficient depends on the
impact speed: ``e_n(eta, beta, chi)`` with ``chi = v_i / v_p`` (eqs. 27-29;
eq. 42 for the ``sqrt`` rule). A measured curve ``e(v)`` therefore fixes the
three groups (eq. 25; eq. 13):

- plasticity ``eta = (kp - k1) / k1``,
- adhesivity ``beta = kc / k1``,
- plastic limit velocity ``v_p = sqrt(k1/mr) kp/(kp - k1) phi_f a12``,

and with a chosen ``k1`` (which sets the contact time, so the time step) the
whole ``pair_coeff`` line: ``kp = k1 (1 + eta)``, ``kc = beta k1``,
``phi_f = v_p sqrt(mr/k1) eta / ((1 + eta) a12)``. Since ``phi_f`` scales as
``k1^(-1/2)``, a fit that needs ``phi_f > 1`` names the smallest ``k1`` that works.

How :func:`calibrate` works (the machinery: :mod:`~mesocontact.scenes.calibration_fit`):

1. Residuals ``e_model - e`` where the pair rebounded, ``max(e_model, 0)``
   where it stuck (``e = 0``): sticking points bound the window
   ``[chi_c1, chi_c2]`` (eqs. 31, 35).
2. ``scipy.optimize.least_squares`` (trust-region reflective, with bounds,
   ``phi_f <= 1`` among them) from the best few points of a coarse grid that
   spans the data's velocities a hundredfold either way, with the closed forms.
3. Data with adhesion (``fa``) or damping are then refitted through the exact
   solver (:func:`mesocontact.engines.exact.collide`, which keeps ``fa`` inside
   the contact and any ``gamma_n``).
4. Uncertainties from the Jacobian at the optimum (``sigma^2 (J^T J)^-1``, with
   ``sigma`` the given uncertainties of ``e`` or the scatter of the rebounding
   points about the fit), optionally also from a wild bootstrap. A parameter
   whose uncertainty exceeds :data:`RTOL_DETERMINED` of its value (for ``beta``:
   of ``max(beta, BETA_SCALE)``) is reported as not determined, with the reason
   where the data's coverage explains it (no point above ``v_p``, none below
   it, ...), and the calibration is ``degenerate`` (a :class:`CalibrationWarning`).

:func:`verify` runs the fitted line in LAMMPS at the measured velocities.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ... import theory
from ...params import Params
from . import calibration_fit as cf
from .calibration_fit import params_for
from .restitution_data import E_RESOLUTION, RestitutionData, check_data
from ..collisions.sweeps import ADHESIVE_STEPS_PER_TC, DEFAULT_STEPS_PER_TC, Grains, restitution_sweep

__all__ = ["calibrate", "Calibration", "CalibrationWarning", "verify", "figure_data",
           "params_for", "RTOL_DETERMINED", "BETA_SCALE", "E_RESOLUTION"]

#: a parameter is "determined" when its standard uncertainty is at most this fraction of it
RTOL_DETERMINED = 0.25
#: scale of beta below which its absolute uncertainty is judged (beta = 0 is a legal value:
#: kc = 0); at beta ~ 0.1 the tensile branch starts to change e visibly near v_p (eq. 27)
BETA_SCALE = 0.1

#: with sigma given, a reduced chi^2 above this is reported (for 30 degrees of freedom
#: chi^2/dof > 2 happens by chance with probability 1e-3)
CHI2_WARN = 2.0


class CalibrationWarning(UserWarning):
    """The data do not determine every parameter (see :attr:`Calibration.notes`)."""


# ------------------------------------------------------------------- result
@dataclass
class Calibration:
    """A fitted parameter set and how well the data determine it.

    Attributes
    ----------
    params : Params
        The fitted contact parameters (``params.pair_coeff()`` is the LAMMPS line).
    eta, beta, v_p : float
        The fitted groups (eq. 25; v_p in distance/time, eq. 13).
    sigma : dict
        Standard uncertainties (1 sigma) of eta, beta, v_p and the derived kp,
        kc, phi_f, from the Jacobian (linearised; ``inf`` along a direction the
        data do not constrain at all).
    covariance : ndarray
        3x3 covariance of (eta, beta, v_p).
    bootstrap : dict or None
        With ``bootstrap=N``: ``{"n": N, "std": {...}, "p16": {...}, "p84": {...}}``
        over the N refits (a wild bootstrap, :func:`calibrate`).
    determined : dict
        Per eta, beta, v_p: whether the data determine it (module docstring).
    notes : list of str
        Why a parameter is not determined, and other findings about the data.
    degenerate : bool
        Some parameter is not determined.
    residual_rms, residual_max : float
        Of ``e_fit - e`` over all collisions (0 for a stuck one the fit sticks too).
    chi2_reduced : float or None
        ``sum(r/sigma)^2 / dof`` when ``sigma`` was given (about 1 for a good fit).
    dof : int
        Rebounding collisions minus 3.
    method : str
        ``"closed forms"`` (eqs. 27-29, 42) or ``"exact solver"`` (adhesion, damping).
    """

    params: Params
    eta: float
    beta: float
    v_p: float
    sigma: dict
    covariance: np.ndarray
    determined: dict
    notes: list
    residual_rms: float
    residual_max: float
    chi2_reduced: float | None
    dof: int
    method: str
    data: RestitutionData
    grains: Grains
    wall: bool
    mr: float
    a12: float
    bootstrap: dict | None = None
    optimizer: dict = field(default_factory=dict)
    _model: cf.Model | None = field(default=None, repr=False)
    _theta: np.ndarray | None = field(default=None, repr=False)

    @property
    def degenerate(self) -> bool:
        return not all(self.determined.values())

    @property
    def chi(self) -> np.ndarray:
        """chi = v_i / v_p of each collision at the fitted v_p (v_i at first contact)."""
        return np.sqrt(self._model.vi2) / self.v_p

    def curve(self, velocity) -> np.ndarray:
        """The fitted e (eq. 16a) at approach speeds ``velocity`` (distance/time).

        Closed forms (eqs. 27-29, 42, 16b) or the exact solver, as in the fit.
        """
        return self._model.e_fit(self._theta, np.atleast_1d(np.asarray(velocity, dtype=float)))

    @property
    def window(self):
        """The sticking window in approach speed ``(v_c1, v_c2)`` (eqs. 31, 35, 39),
        from the closed forms; ``None`` if beta < beta* (no window)."""
        c1, c2 = theory.sticking_window(self.eta, self.beta, self.params.unloading)
        if not np.isfinite(c1):
            return None
        u = self._model.contact_speed2(0.0)     # v_i^2 - v^2: the pull-in of eq. 17
        return tuple(math.sqrt(max((c * self.v_p) ** 2 - u, 0.0)) for c in (c1, c2))

    def rounded(self, digits: int = 6) -> Params:
        """The fitted ``Params`` with k1, kp, kc, phi_f rounded to ``digits`` significant
        digits: a ``pair_coeff`` line to paste (6 digits change e by about 1e-6)."""
        r = {k: float(f"{getattr(self.params, k):.{int(digits)}g}")
             for k in ("k1", "kp", "kc", "phi_f")}
        r["phi_f"] = min(r["phi_f"], 1.0)
        return replace(self.params, **r)

    def summary(self) -> str:
        """A few lines: the fitted groups with uncertainties, the parameters, the notes."""
        s = self.sigma
        p = self.params
        lines = [
            f"eta   = {self.eta:.5g} +/- {s['eta']:.2g}   plasticity (kp - k1)/k1 (eq. 25)",
            f"beta  = {self.beta:.5g} +/- {s['beta']:.2g}   adhesivity kc/k1 (eq. 25)",
            f"v_p   = {self.v_p:.5g} +/- {s['v_p']:.2g}   plastic limit velocity (eq. 13)",
            f"k1 = {p.k1:.6g} (given), kp = {p.kp:.6g} +/- {s['kp']:.2g}, "
            f"kc = {p.kc:.6g} +/- {s['kc']:.2g}, phi_f = {p.phi_f:.5g} +/- {s['phi_f']:.2g}",
        ]
        lines += [f"NOTE: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready: the fitted k1 kp kc phi_f eta beta v_p as top-level keys, and the rest."""
        p = self.params
        d = dict(k1=p.k1, kp=p.kp, kc=p.kc, phi_f=p.phi_f, eta=self.eta, beta=self.beta,
                 v_p=self.v_p, pair_coeff=p.pair_coeff(), sigma=dict(self.sigma),
                 covariance=self.covariance.tolist(), determined=dict(self.determined),
                 degenerate=self.degenerate, notes=list(self.notes),
                 residual_rms=self.residual_rms, residual_max=self.residual_max,
                 chi2_reduced=self.chi2_reduced, dof=self.dof, method=self.method,
                 unloading=p.unloading, n=len(self.data), n_stuck=int(self.data.stuck.sum()),
                 mr=self.mr, a12=self.a12, wall=self.wall, window=self.window,
                 recommended_dt=p.recommended_dt(self.mr))
        if self.bootstrap is not None:
            d["bootstrap"] = self.bootstrap
        return d


# ------------------------------------------------------------ assessment
def _is_determined(name, value, sd):
    if name == "beta":
        return bool(sd <= RTOL_DETERMINED * max(value, BETA_SCALE))
    return bool(sd <= RTOL_DETERMINED * value)


# --------------------------------------------------------------- calibrate
def calibrate(velocity, e, radius, density, k1, unloading="linear", *, radius2=None,
              density2=None, wall=False, sigma=None, adhesion="none", fa=0.0, kca=None,
              damping=0.0, bootstrap=0, seed=0) -> Calibration:
    """Fit ``eta``, ``beta``, ``v_p`` to a measured restitution curve; return the parameters.

    Parameters
    ----------
    velocity : array_like
        Approach speed of each collision before the grains interact (the
        relative normal speed, v_i^inf; for a wall the grain's speed),
        distance/time, > 0.
    e : array_like
        Measured coefficient of restitution (eq. 16a), in [0, 1.5]; exactly 0
        where the pair stuck (a sticking point: the fit must stick there).
    radius, density : float
        Grain 1: radius (distance) and density (mass/distance^3).
    k1 : float
        The loading stiffness to use, force/distance (it sets the contact time
        ``pi sqrt(mr/k1)`` and so the time step; the fit fixes the rest).
    unloading : {"linear", "sqrt"}
        The k2 rule fitted: eq. 10 (eqs. 27-29) or eq. 42.
    radius2, density2 : float, optional
        Grain 2 of an unequal pair (default: equal to grain 1).
    wall : bool
        A grain against a plane wall: mr = m, a12 = 2 radius (docs/model.md sec. 11).
    sigma : float or array_like, optional
        Standard uncertainty of each e. Given, the residuals are weighted by it
        and the uncertainties use it as is (``chi2_reduced`` tells whether it
        matches the scatter); by default the scatter about the fit sets them.
    adhesion, fa, kca : optional
        Non-contact adhesion of the measured material (``"reversible"`` or
        ``"jumpin"``, force ``fa`` > 0, stiffness ``kca`` > 0, both given): the
        fit then goes through the exact solver.
    damping : float
        A known normal viscous damping gamma_n (force*time/distance); > 0 also
        means the exact solver.
    bootstrap : int
        Number of wild-bootstrap copies of the data to refit (0: none): the
        velocities kept, each residual's sign flipped at random. Each is one
        local refit (about a second each with the exact solver).
    seed : int
        Seed of the bootstrap's random generator.

    Returns
    -------
    Calibration
        ``.params`` (``.params.pair_coeff()``), the groups with uncertainties,
        ``.notes``, ``.degenerate``. Degenerate data also raise a
        :class:`CalibrationWarning`.

    Raises
    ------
    ValueError
        Bad data (:func:`mesocontact.scenes.restitution_data.check_data`), bad
        geometry or modes, or a fit that needs ``phi_f > 1`` with this ``k1``
        (the message gives the smallest k1 that works).
    """
    data = check_data(velocity, e, sigma)
    grains, mr, a12 = _geometry(radius, density, radius2, density2, wall)
    k1 = _positive("k1", k1)
    if unloading not in ("linear", "sqrt"):
        raise ValueError(f"unloading ({unloading!r}) must be 'linear' or 'sqrt'")
    if adhesion != "none" and (kca is None or not fa > 0.0):
        raise ValueError(f"adhesion {adhesion!r} needs fa > 0 and kca > 0 (got fa = {fa!r}, "
                         f"kca = {kca!r}); the fit sets kc, so kca cannot default to it")
    modes = dict(unloading=unloading, damping=float(damping), adhesion=adhesion,
                 fa=float(fa), kca=kca)
    Params(k1=k1, kp=2.0 * k1, kc=k1, phi_f=0.5, **modes)     # the modes' own checks
    n_rebound = int(np.sum(~data.stuck))
    if n_rebound < 4:
        raise ValueError(f"only {n_rebound} of the {len(data)} collisions rebound (e > 0): "
                         "fitting eta, beta, v_p and the scatter of e needs at least 4")
    model = cf.Model(data, k1, mr, a12, modes, exact=adhesion != "none" or damping > 0.0)
    bounds = model.bounds()
    best = cf.best_fit(model, bounds)
    fit = _assess(model, best, bounds, bootstrap, seed)
    _check_phi_f_limit(model, best, fit)
    eta, beta, vp = model.natural(best.x)
    cal = Calibration(params=model.params(best.x), eta=eta, beta=beta, v_p=vp,
                      method="exact solver" if model.exact else "closed forms", data=data,
                      grains=grains, wall=bool(wall), mr=mr, a12=a12, _model=model,
                      _theta=best.x, **{k: v for k, v in fit.items() if k != "scale2"})
    if cal.degenerate:
        warnings.warn("calibrate: degenerate data: " + "; ".join(cal.notes),
                      CalibrationWarning, stacklevel=2)
    return cal


def _assess(model, best, bounds, bootstrap, seed):
    """Uncertainties, residuals and notes of the fit ``best`` (a least_squares result)."""
    data, theta = model.data, best.x
    eta, beta, vp = model.natural(theta)
    r = best.fun
    dof = int(np.sum(~data.stuck)) - 3
    given = data.sigma is not None
    # the scatter of e about the fit, but never below E_RESOLUTION (noise-free synthetic
    # data must not make a weakly constrained direction look exact)
    scale2 = 1.0 if given else max(float(np.sum(r[~data.stuck] ** 2) / dof), E_RESOLUTION**2)
    cov = cf.covariance(best.jac, scale2, theta)
    sd = np.sqrt(np.diag(cov))
    phi_f = math.exp(theta[2]) / model.w_cap          # eqs. 11, 13 (may exceed 1 unbounded)
    sigma = dict(eta=sd[0], beta=sd[1], v_p=sd[2], kp=model.k1 * sd[0], kc=model.k1 * sd[1],
                 phi_f=phi_f * sd[3])
    e_fit = model.e_fit(theta)
    boot = cf.bootstrap(model, theta, e_fit, bounds, bootstrap, seed) if bootstrap else None
    values = dict(eta=eta, beta=beta, v_p=vp)
    spread = {k: max(sigma[k], boot["std"][k]) if boot else sigma[k] for k in cf.NAMES}
    determined = {k: _is_determined(k, values[k], spread[k]) for k in cf.NAMES}

    notes = [f"{k} is not determined by the data (standard uncertainty above "
             f"{RTOL_DETERMINED:.0%} of its value)" for k in cf.NAMES if not determined[k]]
    notes += cf.coverage_notes(values, determined, np.sqrt(model.vi2) / vp, data,
                               model.modes["unloading"], e_fit)
    lo, hi = bounds
    edges = [("eta", theta[0] <= lo[0] + 1e-9 or theta[0] >= hi[0] - 1e-9),
             ("beta", theta[1] >= hi[1] * (1 - 1e-9)),
             ("v_p", theta[2] <= lo[2] + 1e-9)]
    notes += [f"{k} ran to the edge of the search range: the data do not bound it"
              for k, hit in edges if hit]
    chi2 = float(np.sum(r**2) / dof) if given else None
    if chi2 is not None and chi2 > CHI2_WARN:
        notes.append(f"reduced chi^2 = {chi2:.3g}: the fit misses the data by more than their "
                     "sigma (sigma too small, or physics the fit leaves out: damping, "
                     "adhesion, the other unloading rule)")
    err = np.where(data.stuck, e_fit, e_fit - data.e)
    return dict(sigma={k: float(x) for k, x in sigma.items()}, covariance=cov[:3, :3],
                determined=determined, notes=notes,
                residual_rms=float(np.sqrt(np.mean(err**2))),
                residual_max=float(np.max(np.abs(err))),
                chi2_reduced=chi2, dof=dof,
                bootstrap=boot, scale2=scale2,
                optimizer=dict(status=int(best.status), message=str(best.message),
                               nfev=int(best.nfev), cost=float(best.cost)))


def _check_phi_f_limit(model, best, fit):
    """At the bound phi_f = 1: do the data want phi_f > 1 (raise, naming the k1 that
    works) or is phi_f merely free along an undetermined direction (a note)?

    Refits without the bound (closed forms) from the bounded optimum; if that lowers
    chi^2 by more than 1 (one standard deviation of one parameter), the data ask for
    phi_f > 1 at this k1.
    """
    if best.x[2] < math.log(model.w_cap) - 1e-9:
        return
    closed = replace(model, exact=False)
    open_box = closed.bounds(phi_f_limit=False)
    free = cf.solve(closed, best.x, open_box)
    free_fit = _assess(closed, free, open_box, 0, 0)
    gain = float(np.sum(closed.residuals(best.x) ** 2) - np.sum(free.fun**2)) \
        / free_fit["scale2"]
    phi_f = math.exp(free.x[2]) / model.w_cap
    if gain > 1.0 and phi_f > 1.0:
        msg = cf.phi_f_message(*closed.natural(free.x), model.k1, phi_f)
        if not all(free_fit["determined"].values()):
            msg += ". The data are degenerate besides: " + "; ".join(free_fit["notes"])
        raise ValueError(msg)
    if all(fit["determined"].values()):
        fit["notes"].append(f"phi_f = 1, its limit (with k1 = {model.k1:g}); without the "
                            f"limit chi^2 would drop by only {gain:.2g}")
    else:
        fit["notes"].append(f"phi_f reached its limit 1 (with k1 = {model.k1:g}) along a "
                            "direction the data leave open: that limit, not the data, "
                            "bounds v_p")


def _positive(name, x):
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} ({x!r}) must be a number > 0") from None
    if not (x > 0.0 and math.isfinite(x)):
        raise ValueError(f"{name} ({x!r}) must be a finite number > 0")
    return x


def _geometry(radius, density, radius2, density2, wall):
    """Grains of the collision and its (mr, a12) (docs/model.md secs. 1, 11)."""
    radius, density = _positive("radius", radius), _positive("density", density)
    r2 = None if radius2 is None else _positive("radius2", radius2)
    d2 = None if density2 is None else _positive("density2", density2)
    g = Grains(radius, density, r2, d2, wall=bool(wall))  # raises for a wall with grain 2
    return g, g.mr, g.a12


# ------------------------------------------------------------------ verify
def verify(cal: Calibration, engine="lammps", steps_per_tc=None, progress=False,
           params: Params | None = None) -> dict:
    """Run the fitted parameters at the measured velocities with ``engine``.

    Two grains as in the fit (``pair_style gran/luding``), or with ``wall=True`` a
    grain on a plane wall (``fix wall/gran/luding``, :func:`mesocontact.impact`).

    ``dt = t_c(kp) / steps_per_tc`` (default 100; 400 with adhesion, whose
    jump at contact makes the error O(dt)). ``params`` replaces ``cal.params``,
    e.g. ``cal.rounded()``, the line that is printed.

    Returns
    -------
    dict
        ``velocity``, ``e`` (engine), ``e_fit`` (the fitted curve), ``e_data``,
        ``max_diff_fit`` = max |e - e_fit|, ``max_diff_data`` = max |e - e_data|,
        ``dt``, ``steps_per_tc``, ``engine``.
    """
    if steps_per_tc is None:
        steps_per_tc = ADHESIVE_STEPS_PER_TC if cal.params.adhesion != "none" \
            else DEFAULT_STEPS_PER_TC
    v = cal.data.velocity
    s = restitution_sweep(params or cal.params, cal.grains, velocity=v, engine=engine,
                          steps_per_tc=steps_per_tc, progress=progress,
                          desc=f"calibration check ({engine})")
    e_fit = cal.curve(v)
    return dict(velocity=v, e=s["e"], e_fit=e_fit, e_data=cal.data.e,
                max_diff_fit=float(np.max(np.abs(s["e"] - e_fit))),
                max_diff_data=float(np.max(np.abs(s["e"] - cal.data.e))),
                dt=s["dt"], steps_per_tc=steps_per_tc, engine=engine)



def figure_data(cal: Calibration, check: dict | None = None, true_curve=None,
                points: int = 400, title: str | None = None) -> dict:
    """What :func:`mesocontact.plots.calibration.plot_calibration` draws.

    Parameters
    ----------
    cal : Calibration
    check : dict, optional
        The result of :func:`verify` (drawn as the LAMMPS points).
    true_curve : tuple, optional
        ``(velocity, e, label)`` of a known curve (synthetic data), drawn dashed.
    points : int
        Points of the fitted line (log-spaced over the data's speeds, widened 30%).
    title : str, optional
        Default "calibration: N collisions".
    """
    v = cal.data.velocity
    line = np.geomspace(v.min() / 1.3, v.max() * 1.3, points)
    if cal.window is not None:
        line = np.unique(np.concatenate([line, cal.window]))
    s, p = cal.sigma, cal.params
    text = "\n".join([
        f"eta  = {cal.eta:.4g} +/- {s['eta']:.1g}",
        f"beta = {cal.beta:.4g} +/- {s['beta']:.1g}",
        f"v_p  = {cal.v_p:.4g} +/- {s['v_p']:.1g}",
        "pair_coeff * *",
        f"  {cal.rounded().pair_coeff()}",
    ])
    rule = "eqs. 27-29" if p.unloading == "linear" else "eqs. 27-29 with eq. 42"
    fit_label = f"fit: {rule}" if cal.method == "closed forms" else "fit: exact solver"
    d = dict(velocity=v, e=cal.data.e, stuck=cal.data.stuck, line_velocity=line,
             line_e=cal.curve(line), fit_at_data=cal.curve(v), fit_label=fit_label,
             window=cal.window, v_p=cal.v_p if cal.params.adhesion == "none" else None,
             check=check, text=text,
             title=title or f"calibration: {len(cal.data)} collisions")
    if true_curve is not None:
        d.update(true_velocity=true_curve[0], true_e=true_curve[1], true_label=true_curve[2])
    return d
