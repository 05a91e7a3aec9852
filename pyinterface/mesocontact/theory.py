"""Closed-form results of Singh, Magnanimo & Luding, "Mesoscale contact models
for sticky particles" (sections 2.2, 3 and 4, appendix B).

All functions are vectorised over numpy arrays (they broadcast their
arguments) and return a Python ``float`` when every argument is a scalar.
Dimensionless groups (paper eq. 25):

- plasticity ``eta = (kp - k1) / k1``
- adhesivity ``beta = kc / k1``
- scaled impact velocity ``chi = v_i / v_p`` with ``v_p = sqrt(k1/mr) delta_p``
  (eq. 13) and ``v_i`` the relative normal speed at first contact (delta = 0).

The restitution results (eqs. 22-43) hold for ``gamma_n = 0`` and ``fa -> 0``
(no non-contact adhesion inside the contact), as in the paper's section 4.

Where the extracted paper text is garbled the formulas were re-derived from the
force law of ``docs/model.md`` sec. 4 by energy balance along the
branches 0 -> dmax (k1, then kp beyond delta_p) -> delta_0 (k2) -> delta_min
(k2) -> 0 (tensile branch ``-kc delta``); each docstring says so. Several
expressions are written in an algebraically simplified but identical form
(noted in the docstrings) because it is free of cancellation.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "k2_ratio",
    "max_overlap",
    "restitution",
    "restitution_squared",
    "restitution_below_limit",
    "restitution_above_limit",
    "restitution_lsd",
    "restitution_walton_braun",
    "restitution_low_chi",
    "restitution_high_chi",
    "decay_exponent",
    "chi_c1",
    "chi_c2",
    "sticking_window",
    "beta_star",
    "sticking_overlap",
    "max_sticking_overlap",
    "pull_in",
    "pull_off",
    "separation_threshold",
    "restitution_total",
    "tuned_kp",
]

_UNLOADING = ("linear", "sqrt")


# ----------------------------------------------------------------- helpers
def _arrays(*xs):
    """Broadcast inputs to float arrays; remember whether all were scalars."""
    scalar = all(np.ndim(x) == 0 for x in xs)
    arrs = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in xs])
    return scalar, [np.array(a, dtype=float) for a in arrs]


def _out(scalar, x):
    return float(x) if scalar else x


def _check_unloading(unloading):
    if unloading not in _UNLOADING:
        raise ValueError(f"unloading ({unloading!r}) must be one of {', '.join(_UNLOADING)}")


def _check_nonneg(**kw):
    for name, v in kw.items():
        if np.any(np.asarray(v, dtype=float) < 0):
            raise ValueError(f"{name} ({v!r}) must be >= 0")


def _x(eta, chi, unloading):
    """eta * s with s = chi (eq. 26) or sqrt(chi) (eq. 42), for chi < 1."""
    return eta * (np.sqrt(chi) if unloading == "sqrt" else chi)


# ------------------------------------------------------------ stiffnesses
def k2_ratio(eta, chi, unloading="linear"):
    """Un/reloading stiffness over loading stiffness, k2 / k1 (eqs. 26, 42).

    ``k2/k1 = 1 + eta chi`` (linear, eq. 26) or ``1 + eta sqrt(chi)`` (sqrt,
    eq. 42) for chi < 1, and ``kp/k1 = 1 + eta`` for chi >= 1. Dimensionless.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, chi=chi)
    scalar, (eta, chi) = _arrays(eta, chi)
    c = np.minimum(chi, 1.0)
    return _out(scalar, 1.0 + _x(eta, c, unloading))


def max_overlap(eta, chi):
    """Largest overlap of a collision over delta_p, dmax / delta_p (eqs. 21a, 23b).

    ``chi`` for chi < 1 (k1 loading, eq. 21a). For chi >= 1 the loading goes
    on along the limit branch kp (delta - delta_p0) (eq. 23b), which gives
    (derived by energy balance, the paper gives only the implicit form)
    ``dmax/delta_p = eta/(1+eta) + sqrt(1/(1+eta)^2 + (chi^2 - 1)/(1+eta))``.
    Independent of the unloading rule and of kc. Dimensionless.
    """
    _check_nonneg(eta=eta, chi=chi)
    scalar, (eta, chi) = _arrays(eta, chi)
    with np.errstate(invalid="ignore"):
        big = eta / (1 + eta) + np.sqrt(1 / (1 + eta) ** 2 + (chi * chi - 1) / (1 + eta))
    return _out(scalar, np.where(chi < 1, chi, big))


# ------------------------------------------------------------ restitution
def _en2_below(eta, beta, chi, unloading):
    """e_n^2 of eq. 27 in the simplified form (1 + beta - beta x)/(1 + beta + x)."""
    x = _x(eta, chi, unloading)
    return (1.0 + beta - beta * x) / (1.0 + beta + x)


def _one_minus_A(eta, beta):
    """1 - A(eta, beta) of eq. 29 = eta (1 + beta) / (1 + beta + eta) = chi_c2^2."""
    return eta * (1.0 + beta) / (1.0 + beta + eta)


def _en2(eta, beta, chi, unloading):
    """Signed e_n^2 (eqs. 27, 28): negative where the pair sticks."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        low = _en2_below(eta, beta, np.minimum(chi, 1.0), unloading)
        high = 1.0 - _one_minus_A(eta, beta) / np.where(chi > 0, chi * chi, 1.0)
    return np.where(chi < 1.0, low, high)


def restitution(eta, beta, chi, unloading="linear"):
    """Normal coefficient of restitution e_n = v_f / v_i (eqs. 27-29, 42).

    For chi < 1 (eq. 27, with x = eta chi; x = eta sqrt(chi) for the ``sqrt``
    rule, eq. 42 in eq. 22)::

        e_n^2 = 1/(1 + x) - beta x^2 / ((1 + x)(1 + beta + x))
              = (1 + beta - beta x) / (1 + beta + x)

    (the second, identical form is used: it has no cancellation). For
    chi >= 1 (eqs. 28-29) ``e_n^2 = 1 + (A - 1)/chi^2`` with
    ``A = e_n(chi = 1)^2``, i.e. ``1 - A = eta (1 + beta)/(1 + beta + eta)``;
    the same for both rules since k2(chi = 1) = kp either way.

    Parameters
    ----------
    eta : float or array_like
        Plasticity (kp - k1)/k1 >= 0 (eq. 25a).
    beta : float or array_like
        Adhesivity kc/k1 >= 0 (eq. 25b).
    chi : float or array_like
        Scaled impact velocity v_i/v_p >= 0 (eq. 25c).
    unloading : {"linear", "sqrt"}
        k2 interpolation rule (eq. 10 / eq. 42).

    Returns
    -------
    float or ndarray
        e_n in [0, 1], dimensionless; exactly 0 where the pair sticks
        (negative e_n^2: sticking window chi_c1 <= chi <= chi_c2), never NaN.
        eta = 0 (kp = k1, elastic) gives 1.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta, chi=chi)
    scalar, (eta, beta, chi) = _arrays(eta, beta, chi)
    e2 = _en2(eta, beta, chi, unloading)
    return _out(scalar, np.sqrt(np.clip(e2, 0.0, 1.0)))


def restitution_squared(eta, beta, chi, unloading="linear"):
    """Signed e_n^2 of eqs. 27-29 (eq. 42 for ``sqrt``): negative where the pair sticks.

    The same expressions as :func:`restitution` before the square root and
    the clip: ``(1 + beta - beta x)/(1 + beta + x)`` for chi < 1 (x = eta chi,
    or eta sqrt(chi)), ``1 - eta (1 + beta)/((1 + beta + eta) chi^2)`` for
    chi >= 1. Smooth across the sticking window edges chi_c1, chi_c2
    (eqs. 31, 35), where it changes sign, so a fit can feel how far inside
    the window a point lies. Dimensionless, never NaN for chi >= 0 (chi = 0
    gives 1).
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta, chi=chi)
    scalar, (eta, beta, chi) = _arrays(eta, beta, chi)
    return _out(scalar, _en2(eta, beta, chi, unloading))


def restitution_below_limit(k1, k2, kc):
    """General e_n^(1) of eq. 22 for a collision that stays below delta_p.

    ``e_n^2 = k1/k2 - (kc/k1) (k2 - k1)^2 / ((k2 + kc) k2)`` with
    k2 = k2(dmax) (eq. 10). Stiffnesses in force/distance; returns the
    dimensionless e_n, 0 where e_n^2 < 0 (sticking).
    """
    scalar, (k1, k2, kc) = _arrays(k1, k2, kc)
    e2 = k1 / k2 - (kc / k1) * (k2 - k1) ** 2 / ((k2 + kc) * k2)
    return _out(scalar, np.sqrt(np.clip(e2, 0.0, None)))


def restitution_above_limit(k1, kp, kc, chi):
    """General e_n^(2) of eq. 24 for a collision beyond the plastic limit (chi >= 1).

    ``e_n^2 = 1 + [-1 + k1/kp - (kc/k1)(kp - k1)^2/((kp + kc) kp)] (v_p/v_i)^2``
    with chi = v_i/v_p. Stiffnesses in force/distance; e_n dimensionless,
    0 where e_n^2 < 0.
    """
    scalar, (k1, kp, kc, chi) = _arrays(k1, kp, kc, chi)
    bracket = -1.0 + k1 / kp - (kc / k1) * (kp - k1) ** 2 / ((kp + kc) * kp)
    e2 = 1.0 + bracket / (chi * chi)
    return _out(scalar, np.sqrt(np.clip(e2, 0.0, None)))


def restitution_lsd(k, gamma, mr):
    """Linear spring-dashpot restitution e_n = exp(-eta0 t_c) (eqs. 4, 5).

    eta0 = gamma/(2 mr), t_c = pi/omega, omega = sqrt(k/mr - eta0^2).
    Units: k force/distance, gamma force*time/distance, mr mass. Returns 0
    when over-critically damped (the pair never separates).
    """
    scalar, (k, gamma, mr) = _arrays(k, gamma, mr)
    eta0 = gamma / (2.0 * mr)
    w2 = k / mr - eta0 * eta0
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(w2 > 0, np.exp(-np.pi * eta0 / np.sqrt(np.where(w2 > 0, w2, 1.0))), 0.0)
    return _out(scalar, e)


def restitution_walton_braun(k1, k2):
    """Walton-Braun restitution sqrt(k1/k2) for kc = 0 and constant k2 (eq. 7)."""
    scalar, (k1, k2) = _arrays(k1, k2)
    return _out(scalar, np.sqrt(k1 / k2))


# ------------------------------------------------------------- asymptotics
def restitution_low_chi(eta, chi, unloading="linear"):
    """Low-velocity approximation e_n ~= 1 - x/2 (sec. 4.1.4, below eq. 29).

    x = eta chi (linear) or eta sqrt(chi) (sqrt). First order of eq. 27 in x,
    independent of beta; the paper quotes it for eta chi < 1e-3.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, chi=chi)
    scalar, (eta, chi) = _arrays(eta, chi)
    return _out(scalar, 1.0 - 0.5 * _x(eta, chi, unloading))


def restitution_high_chi(eta, beta, chi, unloading="linear"):
    """Power-law decay of e_n for 1 << x (but chi < 1), eqs. 40, 41, 43.

    With x = eta chi (linear) or eta sqrt(chi) (sqrt):
    ``e_n ~= sqrt(1/x - beta)`` (eq. 41; valid for x >> beta, 1/eta > beta),
    which for beta = 0 is ``(eta chi)^(-1/2)`` (eq. 40) and, for the sqrt
    rule, ``eta^(-1/2) chi^(-1/4)`` (eq. 43; the extracted paper text shows
    only "proportional to chi^(-1/4)"; the prefactor eta^(-1/2) follows from
    eq. 22 with eq. 42). Returns 0 where 1/x < beta.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta, chi=chi)
    scalar, (eta, beta, chi) = _arrays(eta, beta, chi)
    with np.errstate(divide="ignore"):
        x = _x(eta, chi, unloading)
        e2 = 1.0 / x - beta
    return _out(scalar, np.sqrt(np.clip(e2, 0.0, None)))


def decay_exponent(unloading="linear"):
    """Exponent of the high-speed power law e_n ~ chi^p: -1/2 (eq. 40) or -1/4 (eq. 43)."""
    _check_unloading(unloading)
    return -0.5 if unloading == "linear" else -0.25


# ----------------------------------------------------------------- sticking
def chi_c1(eta, beta, unloading="linear"):
    """Lower edge of the sticking window, where e_n^(1) = 0 (eqs. 30-31).

    Eq. 31: ``chi_c1 = (1 + sqrt(1 + 4 beta (1 + beta))) / (2 beta eta)``, which
    simplifies (1 + 4 beta(1 + beta) = (1 + 2 beta)^2) to
    ``(1 + beta) / (beta eta)``. For the sqrt rule eta chi is replaced by
    eta sqrt(chi), so chi_c1 = ((1 + beta)/(beta eta))^2.
    ``inf`` for beta = 0 or eta = 0. A sticking window exists only if
    chi_c1 <= 1, i.e. beta >= beta* (eq. 39). Dimensionless.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta)
    scalar, (eta, beta) = _arrays(eta, beta)
    with np.errstate(divide="ignore"):
        c = (1.0 + beta) / (beta * eta)
    if unloading == "sqrt":
        c = c * c
    return _out(scalar, c)


def chi_c2(eta, beta):
    """Upper edge of the sticking window, where e_n^(2) = 0 (eqs. 34-35).

    ``chi_c2 = sqrt(1 - 1/(1 + eta) + beta eta^2/((1 + eta)(1 + beta + eta)))
    = sqrt(eta (1 + beta)/(1 + beta + eta)) = sqrt(1 - A)``. Same for both
    unloading rules. Meaningful as a window edge only if chi_c2 >= 1
    (beta >= beta*). Dimensionless.
    """
    _check_nonneg(eta=eta, beta=beta)
    scalar, (eta, beta) = _arrays(eta, beta)
    return _out(scalar, np.sqrt(_one_minus_A(eta, beta)))


def sticking_window(eta, beta, unloading="linear"):
    """The interval [chi_c1, chi_c2] where e_n = 0 (eqs. 31, 35, 39).

    Returns ``(lo, hi)``; both NaN where there is no window (beta < beta*).
    At beta = beta* it shrinks to lo = hi = 1.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta)
    scalar, (eta, beta) = _arrays(eta, beta)
    lo = np.asarray(chi_c1(eta, beta, unloading), dtype=float)
    hi = np.asarray(chi_c2(eta, beta), dtype=float)
    # window iff beta (eta - 1) >= 1, equivalently chi_c1 <= 1 <= chi_c2
    ok = beta * (eta - 1.0) >= 1.0
    lo = np.where(ok, np.minimum(lo, 1.0), np.nan)
    hi = np.where(ok, np.maximum(hi, 1.0), np.nan)
    return _out(scalar, lo), _out(scalar, hi)


def beta_star(eta):
    """Smallest adhesivity for which a pair can stick, beta* = 1/(eta - 1) (eq. 39).

    At beta = beta*, e_n(chi = 1) = 0 and chi_c1 = chi_c2 = 1. ``inf`` for
    eta <= 1 (no sticking possible). Dimensionless.
    """
    _check_nonneg(eta=eta)
    scalar, (eta,) = _arrays(eta)
    with np.errstate(divide="ignore"):
        b = np.where(eta > 1.0, 1.0 / np.where(eta > 1.0, eta - 1.0, 1.0), np.inf)
    return _out(scalar, b)


def sticking_overlap(eta, beta, chi, unloading="linear", formula="exact"):
    """Overlap where a sticking pair first comes to rest, delta_c / delta_p (eqs. 32-37).

    The paper (eqs. 33, 37) assumes the pair stops on the tensile branch:
    ``delta_c/delta_p = chi |e_n| / sqrt(beta)``, |e_n| the square root of the
    magnitude of the (negative) e_n^2 of eq. 27 or 28; ``formula="paper"``
    returns exactly that.

    ``formula="exact"`` (default) also covers the case the paper does not
    treat: for beta > 1 and large eta chi the pair can stop on the k2 branch
    before it reaches delta_min, i.e. at ``2 delta_0 - dmax`` (a k2 oscillation
    around delta_0 that never touches the tensile line). This happens when
    ``x (beta - 1) > 1 + beta`` (x = eta chi or eta sqrt(chi), or eta for
    chi >= 1). Derived by energy balance on the branches of docs/model.md sec. 4.
    Elsewhere both formulas agree.

    Returns
    -------
    float or ndarray
        delta_c / delta_p, NaN where the pair does not stick.
    """
    _check_unloading(unloading)
    _check_nonneg(eta=eta, beta=beta, chi=chi)
    if formula not in ("exact", "paper"):
        raise ValueError(f"formula ({formula!r}) must be 'exact' or 'paper'")
    scalar, (eta, beta, chi) = _arrays(eta, beta, chi)
    e2 = _en2(eta, beta, chi, unloading)
    stuck = e2 < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        paper = chi * np.sqrt(-e2 / beta)
    if formula == "paper":
        return _out(scalar, np.where(stuck, paper, np.nan))
    # exact: energies in units of k1 delta_p^2 / 2, lengths in delta_p
    d = np.minimum(chi, 1.0)
    s = np.sqrt(d) if unloading == "sqrt" else d
    x = eta * s
    delta0 = x / (1.0 + x) * d
    dmin = (1.0 + x) * delta0 / (1.0 + x + beta)
    K0 = np.where(chi < 1.0, chi * chi / (1.0 + x), chi * chi - 1.0 + 1.0 / (1.0 + eta))
    amp = np.sqrt(K0 / (1.0 + x))
    on_k2 = delta0 - amp >= dmin
    res = np.where(on_k2, delta0 - amp, paper)
    return _out(scalar, np.where(stuck, res, np.nan))


def max_sticking_overlap(eta, beta):
    """Largest sticking overlap, at chi = 1 (eq. 38), over delta_p.

    ``delta_c^max/delta_p = sqrt((beta eta^2 - eta - beta - 1)/(beta (1+eta)(1+eta+beta)))``
    (paper's eq. 38, tensile-branch stop as in eqs. 33/37), evaluated in the
    identical form ``(beta eta - beta - 1)/(beta (1 + eta + beta))`` (the
    numerator of eq. 38 is (1 + eta)(beta eta - beta - 1)). NaN where the
    pair does not stick at chi = 1 (beta < beta*), 0 at beta = beta*.
    """
    _check_nonneg(eta=eta, beta=beta)
    scalar, (eta, beta) = _arrays(eta, beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = (beta * eta - beta - 1.0) / (beta * (1.0 + eta + beta))
        r = np.where(arg >= 0, np.sqrt(np.where(arg >= 0, arg, 0.0)), np.nan)
    return _out(scalar, r)


# ------------------------------------------------------- non-contact parts
def separation_threshold(fa, kca, mr):
    """Separation threshold v_f^a = fa / sqrt(mr kca) (eq. 20), distance/time.

    A pair leaving contact at v_f <= v_f^a cannot escape the non-contact
    adhesion range and stays bound.
    """
    scalar, (fa, kca, mr) = _arrays(fa, kca, mr)
    return _out(scalar, fa / np.sqrt(mr * kca))


def pull_in(fa, kca, mr, v_inf, mode="reversible"):
    """Pull-in coefficient eps_i = v_i / v_inf (eq. 17b).

    ``reversible``: ``sqrt(1 + fa^2/(kca mr v_inf^2))`` (energy balance over
    the adhesion range, eq. 17a); ``jumpin`` and ``none``: 1 (no force
    before contact). Units: fa force, kca force/distance, mr mass, v_inf
    distance/time; result dimensionless.
    """
    if mode not in ("reversible", "jumpin", "none"):
        raise ValueError(f"mode ({mode!r}) must be 'reversible', 'jumpin' or 'none'")
    scalar, (fa, kca, mr, v) = _arrays(fa, kca, mr, v_inf)
    if mode != "reversible":
        return _out(scalar, np.ones_like(v))
    return _out(scalar, np.sqrt(1.0 + fa * fa / (kca * mr * v * v)))


def pull_off(fa, kca, mr, v_f):
    """Pull-off coefficient eps_o = v_f^inf / v_f (eq. 19b).

    ``sqrt(1 - fa^2/(kca mr v_f^2))`` for v_f > v_f^a (eq. 20), else 0 (the
    pair stays bound). Dimensionless.
    """
    scalar, (fa, kca, mr, v) = _arrays(fa, kca, mr, v_f)
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = 1.0 - fa * fa / (kca * mr * v * v)
        r = np.where((v > 0) & (arg > 0), np.sqrt(np.where(arg > 0, arg, 0.0)), 0.0)
    return _out(scalar, r)


def restitution_total(params, a12, mr, v_inf):
    """Total restitution e = eps_o e_n eps_i (eq. 16b), paper sec. 3.4 / Fig. 5.

    eps_i from eq. 17b (1 for jump-in), e_n from eqs. 27-29 at
    chi = eps_i v_inf / v_p, eps_o from eq. 19b at v_f = e_n v_i. Like the
    paper's Fig. 5 curve this neglects the non-contact force -fa inside the
    contact (good for small fa; :func:`mesocontact.engines.exact.collide` is exact).
    Damping is only supported for kp == k1 (then e_n is eq. 5).

    Parameters
    ----------
    params : mesocontact.params.Params
    a12 : float or array_like
        Reduced radius, distance.
    mr : float or array_like
        Reduced mass, mass.
    v_inf : float or array_like
        Approach speed at infinite separation, distance/time.
    """
    if params.damping > 0 and not params.elastic:
        raise ValueError(
            f"damping ({params.damping!r}) > 0: the closed forms of eqs. 27-29 hold "
            "only without damping; use mesocontact.exact.collide"
        )
    scalar, (a12, mr, v) = _arrays(a12, mr, v_inf)
    on = params.adhesion != "none"
    eps_i = pull_in(params.fa, params.kca, mr, v, params.adhesion) if on else np.ones_like(v)
    vi = eps_i * v
    if params.elastic:
        en = restitution_lsd(params.k1, params.damping, mr) * np.ones_like(v)
    else:
        chi = vi / params.v_p(mr, a12)
        en = restitution(params.eta, params.beta, chi, params.unloading)
    vf = en * vi
    eps_o = pull_off(params.fa, params.kca, mr, vf) if on else np.where(vf > 0, 1.0, 0.0)
    return _out(scalar, eps_o * en * eps_i)


# -------------------------------------------------------------- tuning (B)
def tuned_kp(k1, kp, phi_f, phi_f_new, unloading="linear"):
    """New limit stiffness kp' for a new plasticity depth phi_f' (appendix B, eq. B.3).

    Linear rule: keeping k2(dmax) of eq. 10 unchanged for dmax below the old
    delta_p requires ``(kp - k1)^2/(kp phi_f) = (kp' - k1)^2/(kp' phi_f')``
    (eq. B.2), solved by
    ``kp' = (2 k1 + A B + sqrt((A B)^2 + 4 k1 A B)) / 2``,
    ``A = (kp - k1)^2/kp``, ``B = phi_f'/phi_f`` (eq. B.3).

    ``unloading="sqrt"`` (our extension, not in the paper): eq. 42 keeps
    k2 unchanged iff ``(kp - k1)^3/(kp phi_f)`` is invariant; the root
    kp' > k1 of ``(kp' - k1)^3 = A3 B kp'``, ``A3 = (kp - k1)^3/kp``, is found
    by a bracketed solve (the left side minus right side is increasing).

    kp == k1 returns k1. Stiffnesses in force/distance.
    """
    _check_unloading(unloading)
    scalar, (k1, kp, phi_f, phi_f_new) = _arrays(k1, kp, phi_f, phi_f_new)
    B = phi_f_new / phi_f
    if unloading == "linear":
        AB = (kp - k1) ** 2 / kp * B
        return _out(scalar, (2.0 * k1 + AB + np.sqrt(AB * AB + 4.0 * k1 * AB)) / 2.0)
    from scipy.optimize import brentq

    out = np.empty_like(k1)
    for i in np.ndindex(k1.shape):
        a, p, b = k1[i], kp[i], B[i]
        C = (p - a) ** 3 / p * b
        if C == 0.0:
            out[i] = a
            continue
        # g(k) = (k - a)^3 - C k, g(a) < 0; g(hi) >= 0 for hi = a + C^(1/2) + C^(1/3) a^(1/3) + ...
        hi = a + math.sqrt(C) + (C * a) ** (1.0 / 3.0) + a
        while (hi - a) ** 3 - C * hi < 0:
            hi *= 2.0
        out[i] = brentq(lambda k: (k - a) ** 3 - C * k, a, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return _out(scalar, out)
