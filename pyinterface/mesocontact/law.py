"""The contact law of ``pair_style gran/luding``, in NumPy.

This module is the one place in Python where the force law of
``docs/model.md`` (secs. 4-7) lives: the adhesive elasto-plastic
normal contact of Singh, Magnanimo & Luding, "Mesoscale contact models for
sticky particles" (Granular Matter 2014), with the branches

* first (plastic) loading ``f = k1 delta`` (eq. 6, upper line), and beyond the
  plastic flow limit ``delta_p`` the limit branch ``f = kp (delta - delta_p0)``
  (eqs. 11, 12, 23);
* un/reloading ``f = k2 (delta - delta0)`` with ``k2`` interpolated between
  ``k1`` and ``kp`` linearly (eq. 10) or by the square root (eq. 42) of
  ``dmax / delta_p``, and ``delta0 = (1 - k1/k2) dmax``;
* the irreversible tensile branch ``f = -kc delta``, on which ``dmax`` is
  lowered so that ``delta_min(dmax) = delta`` (eq. 9);
* non-contact adhesion ``-fa`` (``delta > 0``) and ``-fa - kca delta``
  (``delta_a < delta <= 0``), reversible or jump-in (sec. 2.3);
* linear viscous damping ``gamma_n vn`` for ``delta > 0``;
* optional tangential friction (:func:`tangential_force`, a separate function
  called only when friction is on): a linear tangential spring with damping
  and the adhesion-shifted Coulomb limit ``|f_t| <= mu (f_hys + kc delta)``;
* optional rolling and twisting resistance (:func:`resistance_torques`, with
  :func:`rolling_resistance` and :func:`twisting_resistance`; docs/model.md
  sec. 12): springs on the relative rotation, limited by ``mu_r`` and
  ``mu_o`` times the same load, acting through torques only.  The rolling
  spring and the tangential one are one plane-spring form (``_plane_spring``).

Everything is a pure, vectorised function of per-contact arrays: no loop over
contacts, no state. Optional terms cost nothing when off: the code path is
chosen once per call from the coefficients (elastic ``kp == k1``, damping 0,
adhesion ``none``).

Sign conventions (docs/model.md sec. 1): ``delta > 0`` is overlap, ``vn > 0`` is
approach (``d delta / dt``), ``f > 0`` is repulsive; the force on atom i is
``f n`` with ``n`` pointing from j to i.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "NONE",
    "LOADING",
    "UNLOADING",
    "TENSILE",
    "ADHESION",
    "Coeffs",
    "LawResult",
    "TangentialCoeffs",
    "TangentialResult",
    "RollingCoeffs",
    "TwistingCoeffs",
    "TwistingResult",
    "ResistanceResult",
    "coeffs",
    "contact_force",
    "cross_rows",
    "tangential_coeffs",
    "tangential_force",
    "rolling_coeffs",
    "rolling_resistance",
    "twisting_coeffs",
    "twisting_resistance",
    "resistance_torques",
    "tensile_dmax",
]

#: Branch codes (docs/model.md sec. 4.2, ``compute pair/local ... branch``).
NONE, LOADING, UNLOADING, TENSILE, ADHESION = 0, 1, 2, 3, 4


class Coeffs(NamedTuple):
    """Coefficients of the law, scalars or one value per contact.

    Numeric fields are floats or 1-d arrays (one entry per contact); the two
    modes are single strings shared by all contacts of one call. ``kca`` is
    the resolved adhesion stiffness (0.0 and ``fa = 0.0`` when adhesion is
    ``none``). Build with :func:`coeffs`.
    """

    k1: float | np.ndarray
    kp: float | np.ndarray
    kc: float | np.ndarray
    phi_f: float | np.ndarray
    damping: float | np.ndarray
    fa: float | np.ndarray
    kca: float | np.ndarray
    unloading: str = "linear"
    adhesion: str = "none"


class LawResult(NamedTuple):
    """Output of :func:`contact_force`, one entry per contact.

    Attributes
    ----------
    force : ndarray
        Total normal force f (repulsive > 0), force.
    dmax : ndarray
        History overlap after the call (the input unchanged if ``update`` is
        False), distance.
    touched : ndarray or None
        Jump-in flag after the call (int8; the input unchanged, possibly None,
        unless adhesion is ``jumpin`` and ``update`` is True).
    energy : ndarray
        Recoverable energy (docs/model.md sec. 7), energy.
    branch : ndarray
        int8 branch code: 0 none, 1 loading, 2 un/reloading on k2,
        3 tensile (-kc), 4 non-contact adhesion.
    k2 : ndarray or float
        Un/reloading stiffness of the (possibly reset) history, force/distance.
    load : ndarray or None
        Normal load of the Coulomb limit, ``f_hys + kc delta`` (>= 0 in
        contact, 0 apart), i.e. the hysteretic-plus-adhesion contact force
        ``f_hys - fa`` shifted by ``kc delta + fa``, without the viscous term;
        force. Only computed when asked for (``want_load=True``), else None.
    """

    force: np.ndarray
    dmax: np.ndarray
    touched: np.ndarray | None
    energy: np.ndarray
    branch: np.ndarray
    k2: np.ndarray | float
    load: np.ndarray | None = None


def coeffs(params, index=None) -> Coeffs:
    """Law coefficients from :class:`~mesocontact.params.Params`.

    Parameters
    ----------
    params : Params or sequence of Params
        One parameter set (scalar coefficients), or a table of them (all with
        the same ``unloading`` and ``adhesion`` modes).
    index : array of int, optional
        With a table: row of ``params`` for each contact; the coefficients are
        gathered into per-contact arrays. Without it, arrays of table length.

    Returns
    -------
    Coeffs
    """
    if hasattr(params, "k1"):
        p = params
        on = p.adhesion != "none"
        return Coeffs(float(p.k1), float(p.kp), float(p.kc), float(p.phi_f),
                      float(p.damping), float(p.fa) if on else 0.0,
                      float(p.kca) if on else 0.0, p.unloading, p.adhesion)
    table = list(params)
    if not table:
        raise ValueError("params: empty table of Params")
    modes = {(p.unloading, p.adhesion) for p in table}
    if len(modes) != 1:
        raise ValueError(
            f"params: one law call needs one unloading/adhesion mode, got {sorted(modes)}")
    (unloading, adhesion), = modes
    on = adhesion != "none"
    cols = np.array([[p.k1, p.kp, p.kc, p.phi_f, p.damping,
                      p.fa if on else 0.0, p.kca if on else 0.0] for p in table],
                    dtype=float)
    if index is not None:
        cols = cols[np.asarray(index)]
    return Coeffs(*(np.ascontiguousarray(cols[:, k]) for k in range(7)),
                  unloading=unloading, adhesion=adhesion)


def _at(x, idx):
    """``x[idx]`` for a per-contact array, ``x`` itself for a scalar."""
    return x if np.ndim(x) == 0 else x[idx]


def _sqrt_rule_root(y, c):
    """Positive root s of ``s^3 - y s - c y = 0`` (y > 0, c > 0), vectorised.

    This is ``eta s^3 - eta y s - (1 + beta) y = 0`` divided by eta, with
    ``c = (1 + beta) / eta``. The root is unique and ``s >= 2 sqrt(y/3)``
    (so ``3 s^2 - y >= 2.25 s^2``: the root is simple and well conditioned).
    One real root (discriminant ``c^2/4 - y/27 > 0``): Cardano written as
    ``u + y / (3u)`` with ``u = cbrt(y (c/2 + sqrt(c^2/4 - y/27)))``, a sum of
    two positive terms (no cancellation). Three real roots: the trigonometric
    form of the largest one. Then one Newton step polishes to round-off.
    """
    disc = 0.25 * c * c - y / 27.0
    one = disc > 0.0
    u = np.cbrt(y * (0.5 * c + np.sqrt(np.where(one, disc, 0.0))))
    with np.errstate(divide="ignore", invalid="ignore"):
        s_card = u + y / (3.0 * u)
        arg = np.minimum(1.5 * c * np.sqrt(3.0 / y), 1.0)
        s_trig = 2.0 * np.sqrt(y / 3.0) * np.cos(np.arccos(arg) / 3.0)
    s = np.where(one, s_card, s_trig)
    g = (s * s - y) * s - c * y
    return s - g / (3.0 * s * s - y)


def tensile_dmax(delta, k1, kp, kc, delta_p, unloading="linear"):
    """History overlap whose minimum-force overlap is ``delta`` (eq. 9 inverted).

    Solves ``delta_min(dmax) = (k2(dmax) - k1) / (k2(dmax) + kc) * dmax = delta``
    for ``dmax`` (docs/model.md sec. 4, step 4). Linear rule: the closed form
    ``dmax = (delta + sqrt(delta^2 + 4 delta delta_p (k1 + kc)/(kp - k1))) / 2``;
    sqrt rule: ``dmax = s^2 delta_p`` with s the positive root of
    ``eta s^3 - eta y s - (1 + beta) y = 0``, ``y = delta / delta_p``.
    Requires ``kp > k1`` and ``delta > 0``.

    Returns
    -------
    dmax, s : ndarray
        The history overlap and ``s`` of step 2 (``k2 = k1 + (kp - k1) s``).
    """
    y = delta / delta_p
    c = (k1 + kc) / (kp - k1)          # (1 + beta) / eta
    if unloading == "sqrt":
        s = _sqrt_rule_root(y, c)
        return s * s * delta_p, s
    s = 0.5 * (y + np.sqrt(y * y + 4.0 * c * y))
    return s * delta_p, s


def contact_force(c: Coeffs, delta, vn, dmax, touched, a12, update=True, *,
                  want_load=False, want_branch=True) -> LawResult:
    """Normal force, new history, energy and branch of each contact (docs/model.md secs. 4-7).

    Parameters
    ----------
    c : Coeffs
        Coefficients (see :func:`coeffs`), scalars or one per contact.
    delta : array_like
        Overlap ``a_i + a_j - |r_i - r_j|``, distance.
    vn : array_like
        Normal approach speed ``-(v_i - v_j) . n``, distance/time. Only read
        when some damping is non-zero.
    dmax : array_like
        History overlap (>= 0) before the call, distance.
    touched : array_like or None
        Jump-in flag (0/1) before the call; only read for ``jumpin``.
    a12 : array_like
        Reduced radius ``2 a_i a_j / (a_i + a_j)`` (> 0), distance.
    update : bool
        If False (LAMMPS setup, ``single()``), the history is returned
        unchanged; the force, energy and branch are still those of the updated
        (local) history, i.e. what a real step would compute from this state.
    want_load : bool
        Also return ``load = f_hys + kc delta`` (the Coulomb-limit bracket of
        :func:`tangential_force`); off by default so that frictionless callers
        pay nothing for it.
    want_branch : bool
        Return the branch codes (default); a caller that integrates and never
        reads them (the reference engine's steps) skips them: ``branch`` is
        then None.

    Returns
    -------
    LawResult
    """
    delta, dmax, a12 = np.broadcast_arrays(
        np.atleast_1d(np.asarray(delta, dtype=float)),
        np.asarray(dmax, dtype=float), np.asarray(a12, dtype=float))
    k1, kp, kc = c.k1, c.kp, c.kc
    contact = delta > 0.0
    # step 1: loading raises the history (local copy; written only if update)
    dml = np.where(contact, np.maximum(dmax, delta), 0.0)
    loading = contact & (delta >= dml)
    tens = None
    if np.all(kp == k1):
        # plain linear elasticity: k2 = k1, delta0 = 0, never tensile
        k2 = k1
        f = np.where(contact, k1 * delta, 0.0)
        energy = 0.5 * f * np.where(contact, delta, 0.0)
    else:
        kd = kp - k1
        dp0 = c.phi_f * a12                         # eq. 12
        r = dml * (kd / kp) / dp0                   # dmax / delta_p (0 if kp == k1)
        lim = r >= 1.0
        rc = np.minimum(r, 1.0)
        s = np.sqrt(rc) if c.unloading == "sqrt" else rc
        k2 = k1 + kd * s                            # eq. 10 / eq. 42
        d0 = np.where(lim, dp0, kd * s * dml / k2)  # (1 - k1/k2) min(dmax, delta_p)
        f = np.where(loading, np.where(lim, kp * (delta - dp0), k1 * delta),
                     k2 * (delta - d0))
        tens = contact & (f < -kc * delta)
        if tens.any():
            t = np.flatnonzero(tens)
            dt_, kdt, kct = delta[t], _at(kd, t), _at(kc, t)
            dmax_t, s_t = tensile_dmax(dt_, _at(k1, t), _at(kp, t), kct,
                                       _at(kp, t) * dp0[t] / kdt, c.unloading)
            dml[t] = dmax_t
            k2[t] = _at(k1, t) + kdt * s_t
            f[t] = -kct * dt_
        # as in the C++ law: a contact re-evaluated right after a tensile reset
        # sits on the tensile line to round-off; report it there (same force)
        if want_branch:
            tens = tens | (contact & (f + kc * delta <= 1e-12 * k2 * delta))
        f = np.where(contact, f, 0.0)
        energy = 0.5 * f * f / k2                   # = k2 (delta - delta0)^2 / 2

    load = np.where(contact, f + kc * delta, 0.0) if want_load else None

    adhesion = c.adhesion
    inrange = None
    touched_new = touched
    if adhesion != "none":
        fa, kca = c.fa, c.kca
        with np.errstate(divide="ignore", invalid="ignore"):
            da = np.where(kca > 0.0, -fa / kca, 0.0)
        inrange = ~contact & (delta > da)
        if adhesion == "jumpin":
            t_old = np.zeros(delta.shape, np.int8) if touched is None else \
                np.broadcast_to(np.asarray(touched, dtype=np.int8), delta.shape)
            touched_new = np.where(contact, np.int8(1),
                                   np.where(delta <= da, np.int8(0), t_old)).astype(np.int8)
            inrange &= touched_new.astype(bool)
        u0 = -0.5 * fa * fa / np.where(kca > 0.0, kca, 1.0)        # U(0)
        f = f + np.where(contact, -fa, np.where(inrange, -fa - kca * delta, 0.0))
        energy = energy + np.where(
            contact, u0 - fa * delta,
            np.where(inrange, -(delta - da) * (fa + 0.5 * kca * (delta + da)), 0.0))

    if np.any(c.damping != 0.0):
        f = f + np.where(contact, c.damping * np.asarray(vn, dtype=float), 0.0)

    branch = None
    if want_branch:
        branch = np.where(loading, LOADING, np.where(contact, UNLOADING, NONE))
        if tens is not None:
            branch = np.where(tens, TENSILE, branch)
        if inrange is not None:
            branch = np.where(inrange, ADHESION, branch)
        branch = branch.astype(np.int8)

    if update:
        return LawResult(f, dml, touched_new, energy, branch, k2, load)
    return LawResult(f, dmax, touched, energy, branch, k2, load)


# --------------------------------------------------------------- friction
class TangentialCoeffs(NamedTuple):
    """Tangential friction coefficients, scalars or one value per contact.

    ``kt`` spring stiffness (force/distance, > 0), ``mu`` Coulomb coefficient,
    ``gamma_t`` tangential viscous damping (force*time/distance). Build with
    :func:`tangential_coeffs`.
    """

    kt: float | np.ndarray
    mu: float | np.ndarray
    gamma_t: float | np.ndarray


class TangentialResult(NamedTuple):
    """Output of :func:`tangential_force` (and of :func:`rolling_resistance`,
    the same plane spring: ``force`` is then ``f_r``, ``xi`` the rolling spring,
    ``slip`` its limit), one row per contact.

    Attributes
    ----------
    force : ndarray (M, 3)
        Tangential force on atom i (the atom ``n`` points to), force; the
        force on j is its negative.
    xi : ndarray (M, 3)
        Spring elongation after the call (in the tangent plane; on the Coulomb
        limit when sliding), distance. The input projected, and not
        incremented, when ``update`` is False.
    energy : ndarray (M,)
        ``0.5 kt |xi|^2``, energy.
    slip : ndarray (M,) of bool
        The Coulomb limit was reached (sliding).
    """

    force: np.ndarray
    xi: np.ndarray
    energy: np.ndarray
    slip: np.ndarray


def _coeff_triples(params, index, names, what):
    """(stiffness, coefficient, damping) columns of an optional spring from Params
    (one, or a table with zeros for the rows without it)."""
    if hasattr(params, "k1"):
        if getattr(params, names[0]) is None:
            raise ValueError(f"params: no {what} ({', '.join(names)} are None)")
        return tuple(float(getattr(params, k)) for k in names)
    table = list(params)
    if not table:
        raise ValueError("params: empty table of Params")
    cols = np.array([[getattr(p, k) for k in names] if getattr(p, names[0]) is not None
                     else [0.0, 0.0, 0.0] for p in table], dtype=float)
    if index is not None:
        cols = cols[np.asarray(index)]
    return tuple(np.ascontiguousarray(cols[:, k]) for k in range(3))


def tangential_coeffs(params, index=None) -> TangentialCoeffs:
    """Friction coefficients from :class:`~mesocontact.params.Params`.

    Parameters
    ----------
    params : Params or sequence of Params
        One parameter set (scalar coefficients), or a table of them. Entries
        without friction contribute ``kt = mu = gamma_t = 0`` (no tangential
        force); a single Params must have friction.
    index : array of int, optional
        With a table: row of ``params`` for each contact.
    """
    return TangentialCoeffs(*_coeff_triples(params, index, ("kt", "mu", "gamma_t"),
                                            "tangential friction"))


def cross_rows(a, b):
    """Row-wise cross product of (M, 3) arrays (np.cross is slow for small M)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _plane_spring(k, mu, gamma, n, v, xi, load, dt, update):
    """A spring in the tangent plane with damping and a limit (docs/model.md secs. 10, 12).

    ``f = -(k xi + gamma v)``, ``|f| <= mu max(load, 0)``; in a real step
    ``xi += v dt`` first, always projected onto the plane normal to ``n``;
    beyond the limit ``f`` sits on it along the trial force and ``xi = -f/k``.
    Returns ``TangentialResult(f, xi, 0.5 k |xi|^2, on_limit)``.
    """
    n = np.asarray(n, dtype=float)
    v = np.asarray(v, dtype=float)
    xi = np.array(xi, dtype=float)              # a copy: the caller's array is never written
    if update:
        xi += v * dt
    xi -= np.einsum("ij,ij->i", xi, n)[:, None] * n
    k = np.asarray(k, dtype=float)
    g = np.asarray(gamma, dtype=float)
    col = (lambda a: a[:, None]) if k.ndim else (lambda a: a)      # noqa: E731
    f = -(col(k) * xi + (g[:, None] if g.ndim else g) * v)
    f2 = np.einsum("ij,ij->i", f, f)
    flim = mu * np.maximum(np.asarray(load, dtype=float), 0.0)
    slip = f2 > flim * flim
    if slip.any():
        # onto the limit along the trial force; the spring sits on the limit
        s = np.flatnonzero(slip)
        f[s] *= (_at(flim, s) / np.sqrt(f2[s]))[:, None]
        ks = col(_at(k, s))
        xi[s] = np.divide(-f[s], ks, out=np.zeros_like(f[s]), where=ks > 0.0)
    energy = 0.5 * k * np.einsum("ij,ij->i", xi, xi)
    return TangentialResult(f, xi, energy, slip)


def tangential_force(c: TangentialCoeffs, n, vt, xi, load, dt, update=True) -> TangentialResult:
    """Tangential force with the adhesion-shifted Coulomb limit (contacts only).

    The tangential spring ``xi`` (a 3-vector per contact, kept in the tangent
    plane) and damping give the trial force ``f_t = -(kt xi + gamma_t v_t)``.
    The Coulomb limit is ``|f_t| <= mu * max(load, 0)`` with ``load = f_hys +
    kc delta`` (:attr:`LawResult.load`): the hysteretic-plus-adhesion contact
    force ``f_hys - fa`` plus ``kc delta + fa``, without the viscous term, so
    that an adhesive contact resists sliding even under tension. When the
    trial force exceeds the limit the contact slides: ``f_t`` is scaled onto
    the limit along the trial direction and the spring is set to ``xi =
    -f_t / kt`` (it sits on the limit).

    In a real step (``update``) the spring first advances, ``xi += v_t dt``;
    then (always) it is projected onto the current tangent plane, ``xi -=
    (xi . n) n``. Sliding and projection change the returned ``xi`` only; the
    caller stores it in real steps.

    Parameters
    ----------
    c : TangentialCoeffs
        Scalars or one value per contact.
    n : array_like (M, 3)
        Unit normals, from j to i.
    vt : array_like (M, 3)
        Tangential velocity of i relative to j at the contact point,
        ``v_r - (v_r . n) n + n x (a_i w_i + a_j w_j)``, distance/time.
    xi : array_like (M, 3)
        Spring before the call, distance.
    load : array_like (M,)
        Normal load of the Coulomb limit, force.
    dt : float
        Time step, time.
    update : bool
        Real step (advance the spring) or setup (do not).

    Returns
    -------
    TangentialResult
    """
    return _plane_spring(c.kt, c.mu, c.gamma_t, n, vt, xi, load, dt, update)


# ------------------------------------------------- rolling and twisting
class RollingCoeffs(NamedTuple):
    """Rolling resistance coefficients, scalars or one value per contact
    (docs/model.md sec. 12): spring ``kr`` (force/distance), limit coefficient
    ``mu_r`` (1), damping ``gamma_r`` (force*time/distance). Build with
    :func:`rolling_coeffs`."""

    kr: float | np.ndarray
    mu_r: float | np.ndarray
    gamma_r: float | np.ndarray


class TwistingCoeffs(NamedTuple):
    """Twisting resistance coefficients ``ko``, ``mu_o``, ``gamma_o`` (as
    :class:`RollingCoeffs`). Build with :func:`twisting_coeffs`."""

    ko: float | np.ndarray
    mu_o: float | np.ndarray
    gamma_o: float | np.ndarray


class TwistingResult(NamedTuple):
    """Output of :func:`twisting_resistance`, one entry per contact: the twisting
    "force" ``f_o`` (force; the torque on i is ``a' f_o n``), the spring ``xi_o``
    after the call (distance), the energy ``0.5 ko xi_o^2`` and whether ``f_o``
    sits on its limit."""

    force: np.ndarray
    xi: np.ndarray
    energy: np.ndarray
    slip: np.ndarray


class ResistanceResult(NamedTuple):
    """Output of :func:`resistance_torques`, one row per contact.

    Attributes
    ----------
    torque : ndarray (M, 3)
        Torque on atom i, ``a' n x f_r + a' f_o n``; on j its negative
        (torque).
    energy : ndarray (M,)
        ``0.5 kr |xi_r|^2 + 0.5 ko xi_o^2``, energy.
    rolling : TangentialResult or None
        ``f_r``, ``xi_r`` (after the call), its energy and whether ``f_r``
        sits on the limit ``mu_r load``; None without rolling resistance.
    twisting : TwistingResult or None
        The same for ``f_o`` and ``xi_o``; None without twisting resistance.
    rolling_torque : ndarray (M, 3) or None
        Its part ``a' n x f_r`` (LAMMPS ``compute pair/local p11 p12 p13``).
    twisting_torque : ndarray (M,) or None
        ``a' f_o``, the twisting torque on i along n (``p14``).
    """

    torque: np.ndarray
    energy: np.ndarray
    rolling: TangentialResult | None
    twisting: TwistingResult | None
    rolling_torque: np.ndarray | None
    twisting_torque: np.ndarray | None


def rolling_coeffs(params, index=None) -> RollingCoeffs:
    """Rolling resistance coefficients from Params (as :func:`tangential_coeffs`;
    rows without rolling resistance are zeros)."""
    return RollingCoeffs(*_coeff_triples(params, index, ("kr", "mu_r", "gamma_r"),
                                         "rolling resistance"))


def twisting_coeffs(params, index=None) -> TwistingCoeffs:
    """Twisting resistance coefficients from Params (as :func:`tangential_coeffs`;
    rows without twisting resistance are zeros)."""
    return TwistingCoeffs(*_coeff_triples(params, index, ("ko", "mu_o", "gamma_o"),
                                          "twisting resistance"))


def rolling_resistance(c: RollingCoeffs, n, vr, xi_r, load, dt, update=True) -> TangentialResult:
    """The rolling "force" ``f_r = -(kr xi_r + gamma_r v_r)``, ``|f_r| <= mu_r
    max(load, 0)`` (docs/model.md sec. 12): the plane spring of
    :func:`tangential_force` with the rolling coefficients. ``vr`` is the
    rolling velocity ``a' (w_i - w_j) x n`` (M, 3), distance/time; ``xi_r``
    the rolling spring, the same seen from either grain; on the limit
    ``xi_r = -f_r / kr``."""
    return _plane_spring(c.kr, c.mu_r, c.gamma_r, n, vr, xi_r, load, dt, update)


def twisting_resistance(c: TwistingCoeffs, vo, xi_o, load, dt, update=True) -> TwistingResult:
    """The twisting "force" ``f_o = -(ko xi_o + gamma_o v_o)``, ``|f_o| <= mu_o
    max(load, 0)`` (docs/model.md sec. 12), for the twisting velocity
    ``v_o = a' n . (w_i - w_j)`` (M,) and the scalar spring ``xi_o``
    (advanced by ``v_o dt`` in real steps; on the limit ``xi_o = -f_o / ko``)."""
    vo = np.asarray(vo, dtype=float)
    xi = np.array(xi_o, dtype=float)
    if update:
        xi += vo * dt
    ko = np.asarray(c.ko, dtype=float)
    f = -(ko * xi + c.gamma_o * vo)
    flim = c.mu_o * np.maximum(np.asarray(load, dtype=float), 0.0)
    slip = np.abs(f) > flim
    if slip.any():
        s = np.flatnonzero(slip)
        f[s] = np.where(f[s] > 0.0, 1.0, -1.0) * _at(flim, s)
        ks = _at(ko, s)
        xi[s] = np.divide(-f[s], ks, out=np.zeros_like(f[s]), where=ks > 0.0)
    return TwistingResult(f, xi, 0.5 * ko * xi * xi, slip)


def resistance_torques(roll, twist, n, w, arm, xi_r, xi_o, load, dt,
                       update=True) -> ResistanceResult:
    """Rolling and twisting torques of contacts (docs/model.md sec. 12).

    With the arm ``a' = a_i a_j / (a_i + a_j) = a12 / 2`` (``a_i`` against a
    plane wall) and ``w = w_i - w_j`` (against a wall, ``w_i`` minus the
    wall's angular velocity): rolling velocity ``v_r = a' w x n``, twisting
    velocity ``v_o = a' n . w``; the torque on i is ``a' n x f_r + a' f_o n``
    (:func:`rolling_resistance`, :func:`twisting_resistance`), on j its
    negative, and there is no force.  Seen from j (``n -> -n``, ``w -> -w``)
    ``v_r`` and ``v_o`` are unchanged: the springs are the same for both
    grains.  A term whose coefficients are None is not computed.

    Parameters
    ----------
    roll : RollingCoeffs or None
    twist : TwistingCoeffs or None
    n : ndarray (M, 3)
        Unit normals, from j to i.
    w : ndarray (M, 3)
        Relative angular velocity ``w_i - w_j``, 1/time.
    arm : float or ndarray (M,)
        ``a'``, distance.
    xi_r : ndarray (M, 3) or None
        Rolling springs before the call (read only with ``roll``), distance.
    xi_o : ndarray (M,) or None
        Twisting springs before the call (read only with ``twist``), distance.
    load : ndarray (M,)
        The Coulomb load ``f_hys + kc delta`` (:attr:`LawResult.load`), force.
    dt : float
        Time step, time.
    update : bool
        Real step (springs advanced) or setup (not).

    Returns
    -------
    ResistanceResult
    """
    n = np.asarray(n, dtype=float)
    w = np.asarray(w, dtype=float)
    arm = np.asarray(arm, dtype=float)
    col = arm[:, None] if arm.ndim else arm
    torque = np.zeros(n.shape)
    energy = np.zeros(len(n))
    rr = tr = t_r = t_o = None
    if roll is not None:
        rr = rolling_resistance(roll, n, col * cross_rows(w, n), xi_r, load, dt, update)
        t_r = col * cross_rows(n, rr.force)
        torque += t_r
        energy += rr.energy
    if twist is not None:
        tr = twisting_resistance(twist, arm * np.einsum("ij,ij->i", n, w), xi_o, load, dt,
                                 update)
        t_o = arm * tr.force
        torque += t_o[:, None] * n
        energy += tr.energy
    return ResistanceResult(torque, energy, rr, tr, t_r, t_o)
