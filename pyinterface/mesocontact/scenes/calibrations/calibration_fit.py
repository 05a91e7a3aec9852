"""The least-squares machinery behind :func:`mesocontact.calibrate`.

What is fitted: ``theta = (ln eta, beta, ln w)`` with ``w = v_p eta/(1 + eta)``,
which by eqs. 11 and 13 is ``sqrt(k1/mr) phi_f a12``. So ``phi_f = w / w_cap``
with ``w_cap = a12 sqrt(k1/mr)``, and the model's rule ``0 < phi_f <= 1``
(docs/model.md sec. 2) is a plain bound ``ln w <= ln w_cap`` for scipy's
``least_squares``: no fit, however degenerate the data, leaves the model's
domain. ``eta`` and ``w`` are fitted as logarithms (they span decades), ``beta``
as itself (``beta = 0``, kc = 0, is legal).

The residuals (:meth:`Model.misfit`): ``e_model - e`` for a collision that
rebounded, ``max(e_model, 0)`` for one that stuck (``e = 0``: the model must
stick there too, anything inside the window fits it). In the closed forms
``e_model`` is the signed square root of the signed ``e_n^2``
(:func:`mesocontact.theory.restitution_squared`; eqs. 27-29, 42), negative inside
the sticking window, so a point on the wrong side of a window edge is pulled
across it smoothly; with non-contact adhesion it is combined with pull-in and
pull-off (eq. 16b) as ``e^2 = (e_n^2 v_i^2 - fa^2/(kca mr)) / v^2``. Through the
exact solver ``e_model`` is its ``e`` (eq. 16a, fa and damping inside the contact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from ... import theory
from ...params import Params
from .restitution_data import RestitutionData

#: the fitted groups, in the order of :data:`QUANTITIES`' first three
NAMES = ("eta", "beta", "v_p")
#: search box: eta in [1e-4, 1e5]; beta in [0, 1e4]; v_p within SPAN of the data's speeds
ETA_RANGE = (1e-4, 1e5)
BETA_MAX = 1e4
SPAN = 1e4


def params_for(eta, beta, v_p, k1, mr, a12, *, unloading="linear", damping=0.0,
               adhesion="none", fa=0.0, kca=None) -> Params:
    """The ``Params`` with plasticity ``eta``, adhesivity ``beta`` and limit velocity ``v_p``.

    ``kp = k1 (1 + eta)``, ``kc = beta k1`` (eq. 25) and, from eq. 13 with eq. 11,
    ``phi_f = v_p sqrt(mr/k1) eta / ((1 + eta) a12)``.

    Parameters
    ----------
    eta, beta : float
        Dimensionless, eta > 0, beta >= 0.
    v_p : float
        Plastic limit velocity, distance/time.
    k1 : float
        Loading stiffness, force/distance (the user's choice: it sets the contact time).
    mr, a12 : float
        Reduced mass and reduced radius of the collision.

    Raises
    ------
    ValueError
        If ``phi_f > 1`` would be needed: the message gives the smallest ``k1``
        that keeps ``phi_f <= 1`` (phi_f scales as k1^-1/2 at fixed eta, beta, v_p).
    """
    phi_f = v_p * math.sqrt(mr / k1) * eta / ((1.0 + eta) * a12)
    if phi_f > 1.0 + 1e-12:
        raise ValueError(phi_f_message(eta, beta, v_p, k1, phi_f))
    return Params(k1=k1, kp=k1 * (1.0 + eta), kc=beta * k1, phi_f=min(phi_f, 1.0),
                  damping=damping, unloading=unloading, adhesion=adhesion, fa=fa, kca=kca)


def phi_f_message(eta, beta, v_p, k1, phi_f):
    return (f"the fit (eta = {eta:.4g}, beta = {beta:.4g}, v_p = {v_p:.4g}) needs "
            f"phi_f = {phi_f:.4g} with k1 = {k1:g}, but phi_f must satisfy 0 < phi_f <= 1 "
            f"(docs/model.md sec. 2: the plastic overlap phi_f a12 cannot exceed a12); "
            f"phi_f scales as k1^-1/2 at fixed eta, beta, v_p, so choose "
            f"k1 >= {k1 * phi_f * phi_f:.4g}")


def signed_sqrt(x):
    return np.sign(x) * np.sqrt(np.abs(x))


@dataclass
class Model:
    """e at the data's velocities for a trial ``theta`` (module docstring)."""

    data: RestitutionData
    k1: float
    mr: float
    a12: float
    modes: dict                  # unloading, damping, adhesion, fa, kca (Params keywords)
    exact: bool

    def __post_init__(self):
        v, m = self.data.velocity, self.modes
        self.u = m["fa"] ** 2 / (m["kca"] * self.mr) if m["adhesion"] != "none" else 0.0
        self.vi2 = self.contact_speed2(v)
        self.weight = 1.0 if self.data.sigma is None else 1.0 / self.data.sigma
        self.w_cap = self.a12 * math.sqrt(self.k1 / self.mr)    # w at phi_f = 1

    def contact_speed2(self, v):
        """v_i^2 at first contact: reversible adhesion speeds the pair up (eq. 17)."""
        return v * v + (self.u if self.modes["adhesion"] == "reversible" else 0.0)

    # ------------------------------------------------------------- theta
    @staticmethod
    def natural(theta):
        """(eta, beta, v_p) of ``theta`` (module docstring)."""
        eta, w = math.exp(theta[0]), math.exp(theta[2])
        return eta, float(theta[1]), w * (1.0 + eta) / eta

    @staticmethod
    def theta(eta, beta, v_p):
        return np.array([np.log(eta), beta, np.log(v_p * eta / (1.0 + eta))])

    def params(self, theta) -> Params:
        """The Params of ``theta`` (:func:`params_for`; phi_f = w / w_cap)."""
        return params_for(*self.natural(theta), self.k1, self.mr, self.a12, **self.modes)

    # ------------------------------------------------------------- model e
    def closed(self, eta, beta, vp, v=None):
        """Signed e of eqs. 27-29 (42) with pull-in/pull-off (eq. 16b); broadcasts."""
        v = self.data.velocity if v is None else v
        vi2 = self.vi2 if v is self.data.velocity else self.contact_speed2(v)
        chi = np.sqrt(vi2) / vp
        en2 = np.minimum(theory.restitution_squared(eta, beta, chi, self.modes["unloading"]), 1.0)
        if self.u == 0.0:
            return signed_sqrt(en2)
        return signed_sqrt((en2 * vi2 - self.u) / (v * v))

    def exact_e(self, params: Params, v=None):
        """e (eq. 16a) from the exact solver at approach speeds ``v`` (default: the data's)."""
        from ...engines.exact import collide  # noqa: PLC0415

        v = self.data.velocity if v is None else np.atleast_1d(v)
        return np.array([collide(params, self.a12, self.mr, float(x)).e for x in v])

    def e_fit(self, theta, v=None):
        """The model's e (>= 0) at ``v`` (default: the data's velocities)."""
        if self.exact:
            return self.exact_e(self.params(theta), v)
        return np.clip(self.closed(*self.natural(theta), v=v), 0.0, None)

    def misfit(self, m):
        """Weighted residuals of model e ``m`` (last axis: the collisions)."""
        return np.where(self.data.stuck, np.maximum(m, 0.0), m - self.data.e) * self.weight

    def residuals(self, theta):
        if self.exact:
            return self.misfit(self.exact_e(self.params(theta)))
        return self.misfit(self.closed(*self.natural(theta)))

    # ------------------------------------------------------------- search
    def bounds(self, phi_f_limit=True):
        """Box of theta; without ``phi_f_limit`` the upper end of w is the data's range."""
        v = self.data.velocity
        w_hi = math.log(v.max() * SPAN)
        if phi_f_limit:
            w_hi = min(w_hi, math.log(self.w_cap))
        w_lo = min(math.log(v.min() / SPAN * ETA_RANGE[0]), w_hi - 1.0)
        return (np.array([math.log(ETA_RANGE[0]), 0.0, w_lo]),
                np.array([math.log(ETA_RANGE[1]), BETA_MAX, w_hi]))

    def starts(self, count=6):
        """Starts for the local fits: the best ``count`` well-separated points of a coarse
        (eta, beta, v_p) grid (closed forms, spanning the data's speeds a hundredfold
        either way), by the weighted cost and, if sigma is given, also by the unweighted
        one (a few very precise points can hide the right basin from the weighted grid)."""
        v = self.data.velocity
        etas = np.geomspace(1e-2, 1e3, 26)
        betas = np.concatenate([[0.0], np.geomspace(1e-2, 1e2, 13)])
        decades = math.log10(v.max() / v.min()) + 4.0
        vps = np.geomspace(v.min() / 100.0, v.max() * 100.0, int(8 * decades) + 1)
        E, B, V = np.meshgrid(etas, betas, vps, indexing="ij")
        r = self.misfit(self.closed(E[..., None], B[..., None], V[..., None])) / self.weight
        costs = [np.sum((r * self.weight) ** 2, axis=-1)]
        if self.data.sigma is not None:
            costs.append(np.sum(r * r, axis=-1))
        picked = []
        for cost in costs:
            mine = []
            for flat in np.argsort(cost, axis=None):
                ijk = np.array(np.unravel_index(flat, cost.shape))
                if all(np.max(np.abs(ijk - q)) > 2 for q in picked + mine):
                    mine.append(ijk)
                    if len(mine) == count:
                        break
            picked += mine
        return [self.theta(E[tuple(q)], B[tuple(q)], V[tuple(q)]) for q in picked]


def solve(model: Model, x0, bounds, jac="3-point"):
    """scipy's trust-region reflective least squares from ``x0``, inside ``bounds``.

    The exact solver's e is exact to round-off, so finite-difference steps of
    1e-7 (relative) are clean; the closed forms take scipy's default steps.
    """
    x0 = np.clip(x0, bounds[0], bounds[1])
    return least_squares(model.residuals, x0, bounds=bounds, x_scale="jac", method="trf",
                         jac=jac, diff_step=1e-7 if model.exact else None)


def best_fit(model: Model, bounds):
    """Local fits from the grid's best starts (closed forms); the best, polished with a
    3-point Jacobian; then, for the exact model, refitted through the exact solver."""
    closed = replace(model, exact=False) if model.exact else model
    fits = [solve(closed, x0, bounds, jac="2-point") for x0 in closed.starts()]
    best = solve(closed, min(fits, key=lambda r: r.cost).x, bounds)
    if model.exact:
        best = solve(model, best.x, bounds, jac="2-point")
    return best


# ----------------------------------------------------------- uncertainties
def covariance(jac, scale2, theta):
    """Covariance of (eta, beta, v_p, phi_f) from the Jacobian in theta.

    ``scale2 (J^T J)^-1`` through the SVD of J, propagated linearly
    (d eta = eta d ln eta; d v_p = v_p (d ln w - d ln eta / (1 + eta)); d phi_f /
    phi_f = d ln w). A direction of theta the data do not constrain at all
    (singular value below 1e-12 of the largest) gives ``inf`` to every quantity
    that depends on it.
    """
    eta = math.exp(theta[0])
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    tiny = s <= s[0] * 1e-12 if s.size and s[0] > 0 else np.ones(s.shape, dtype=bool)
    inv = np.where(tiny, 0.0, 1.0 / np.where(tiny, 1.0, s) ** 2)
    _, _, vp = Model.natural(theta)
    g = np.array([[eta, 0.0, 0.0], [0.0, 1.0, 0.0], [-vp / (1.0 + eta), 0.0, vp],
                  [0.0, 0.0, 1.0]])        # rows: d(eta, beta, v_p, ln phi_f)/d theta
    a = g @ vt.T                           # columns: the singular directions
    cov = (a * inv) @ a.T * scale2
    free = np.abs(a[:, tiny]) > 1e-9 * np.abs(a).max(axis=1, keepdims=True)
    cov[np.diag_indices(len(g))] = np.where(free.any(axis=1), np.inf, np.diag(cov))
    return cov


def bootstrap(model: Model, theta, e_fit, bounds, n, seed):
    """Refit ``n`` wild-bootstrap copies of the data from ``theta``.

    The velocities are the experimenter's choice, so they stay; each rebounding
    e becomes ``e_fit + w r`` with its residual r = e - e_fit and a random sign
    w = +-1 (Rademacher weights: the wild bootstrap, which keeps each point's own
    scatter); stuck collisions stay stuck. Resampling the collisions instead
    would drop the few points at the window edges that fix it, and so measure
    another experiment.

    Returns ``{"n", "std", "p16", "p84"}``, each a dict over eta, beta, v_p.
    """
    n = int(n)
    if n < 2:
        raise ValueError(f"bootstrap ({n!r}) must be 0 (none) or at least 2 copies")
    rng = np.random.default_rng(seed)
    d = model.data
    r = np.where(d.stuck, 0.0, d.e - e_fit)
    out = []
    for _ in range(n):
        flip = rng.choice((-1.0, 1.0), r.size)
        e_new = np.where(d.stuck, 0.0, np.maximum(e_fit + flip * r, 1e-9))
        copy = replace(model, data=replace(d, e=e_new))
        out.append(copy.natural(solve(copy, theta, bounds, jac="2-point").x))
    a = np.array(out)
    return dict(n=n, std=dict(zip(NAMES, a.std(axis=0, ddof=1).tolist())),
                p16=dict(zip(NAMES, np.percentile(a, 16, axis=0).tolist())),
                p84=dict(zip(NAMES, np.percentile(a, 84, axis=0).tolist())))


# ------------------------------------------------------------------ notes
def coverage_notes(values, determined, chi, data, unloading, e_fit):
    """Why the undetermined parameters are undetermined, from where the collisions lie."""
    eta, vp = values["eta"], values["v_p"]
    notes = []
    above = chi >= 1.0
    if not above.any():
        combo, value = ("eta/v_p", eta / vp) if unloading == "linear" \
            else ("eta/sqrt(v_p)", eta / math.sqrt(vp))
        rule = "eq. 27" if unloading == "linear" else "eq. 27 with eq. 42"
        notes.append(
            f"no collision at or above the fitted v_p = {vp:.4g} (chi >= 1): below v_p, e "
            f"depends on eta and v_p only through eta chi ({rule}), so the data fix "
            f"{combo} = {value:.4g} (the invariant (kp - k1)^2/(kp phi_f) of appendix B, "
            f"eq. B.2) but not eta and v_p apart, and show only v_p > "
            f"{data.velocity.max():.4g}. Add faster collisions")
    elif above.all():
        beta = values["beta"]
        one = eta * (1 + beta) / (1 + beta + eta) * vp * vp
        notes.append(
            f"every collision is at or above the fitted v_p (chi >= 1): there eqs. 28-29 "
            f"depend on the parameters only through (1 - A) v_p^2 = eta (1 + beta)/(1 + beta "
            f"+ eta) v_p^2 = {one:.4g}, one number. Add slower collisions")
    if np.min(e_fit) > 0.9 and not all(determined.values()):
        notes.append(f"the fitted e stays above 0.9 at every measured speed (eta = {eta:.2g}): "
                     "the collisions are nearly elastic, and the small dip in e cannot fix "
                     "eta, beta and v_p")
    elif not determined["beta"] and above.any() and not above.all():
        notes.append("beta changes e only near v_p and through the sticking window (eqs. 27, "
                     "31, 35); the data constrain it weakly there")
    return notes
