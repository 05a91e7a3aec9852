"""Event-driven exact solver for one normal pair collision.

The force law of ``docs/model.md`` (secs. 4-6) is piecewise linear in
the overlap delta: on every branch the relative motion

    mr delta'' = -f = -(k delta + gamma delta' - F)

is a linear ODE with constant coefficients (``k`` may be positive, zero or
negative), solved in closed form. Branches (``k``, ``F``; ``fc`` is ``fa``
when adhesion is on, else 0; ``gamma`` is the damping, only for delta > 0):

=========  ====================================  ===============================
branch     force f                               valid while
=========  ====================================  ===============================
free       0                                     delta <= delta_a (or <= 0)
ramp       -fa - kca delta                       delta_a < delta <= 0 (adhesion)
load1      k1 delta - fc + gamma delta'          delta > dmax, delta < delta_p
loadp      kp (delta - delta_p0) - fc + ...      delta > dmax >= delta_p
k2         k2 (delta - delta0) - fc + ...        delta_min <= delta <= dmax
tensile    -kc delta - fc + gamma delta'         0 < delta < delta_min(dmax)
=========  ====================================  ===============================

(k2, delta0, delta_min depend on the fixed dmax, docs/model.md sec. 4.) Within a
branch the motion is split at turning points (delta' = 0), so every piece is
monotone; the next event is the first crossing of the branch's boundary in the
direction of motion inside the piece (found by ``brentq`` on a bracket that
contains exactly one root), else the turning point itself. Without damping the
speed at a crossing comes from energy conservation on the branch (exact to
round-off), the crossing time from the root finder.

Events (``kind`` in :attr:`Collision.events`):

``start``          t = 0: at delta_a (reversible) or 0 (none, jump-in)
``contact``        delta = 0 inward (jump-in: the force jumps to -fa)
``plastic_limit``  loading reaches delta_p (k1 -> kp limit branch)
``max``            loading turning point: dmax fixed, unloading on k2
``reload``         k2 reaches dmax inward: back to loading
``tensile``        k2 reaches delta_min outward: tensile branch -kc delta
``tensile_turn``   turning point on the tensile branch: dmax lowered so that
                   delta_min(dmax) = delta, re-loading on the new k2
``separation``     delta = 0 outward (end of contact)
``ramp_turn``      turning point in the adhesion range: the pair is bound
``escape``         delta = delta_a outward: free flight, final
``bound``          energy test (iii) below: the pair can never escape
``stuck``          the pair stays on one contact branch forever (periodic
                   orbit without damping, decaying with damping): final

"Stuck" is decided rigorously: (i) a k2 half-oscillation that starts at a
turning point and ends at the next one without leaving the branch repeats
forever (without damping) or with shrinking amplitude (with damping);
(ii) a pair that turns inside the adhesion range (left contact slower than
v_f^a, eq. 20) never escapes, because the ramp is conservative and a contact
cycle (starting at dmax = 0) cannot gain energy; (iii) more generally the
recoverable energy E = K + U of docs/model.md sec. 7 never increases (on k2 it is
conserved without damping; on loading, on the tensile branch with its
continuous dmax reset and through the damping it decreases, and the jump-in
lowers it by U(0) < 0), while escaping needs E >= 0 (adhesion) and, to leave
contact with history dmax, E >= U(0) + (kc/2) delta_min^2 (k2 + kc)/k2, a
bound that grows with dmax; at any event where E is below the larger of the
two, the pair is bound for good (event ``bound``). After that the solver only goes on until the
first outward stop (delta_c) is known (with ``record=True``: until a final
closed form, 64 more events, or t_max if given);
this ends endless cycles (e.g. tensile -> reload -> kp limit -> tensile ...
converging only asymptotically) that have no closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..params import Params, reduced_mass, reduced_radius, sphere_mass
from .exact_pieces import _k2_arrays, _Law, _next_event, dmax_from_tensile

__all__ = ["Collision", "collide", "collide_spheres", "pair_geometry", "dmax_from_tensile"]

#: events recorded after a pair is proven bound (record=True, no t_max)
_RECORD_AFTER_BOUND = 64
_INF = math.inf


# ======================================================================
# Result
# ======================================================================
@dataclass
class Collision:
    """Outcome of :func:`collide` (all in the caller's units).

    Attributes
    ----------
    e : float
        Separation speed at infinity over approach speed at infinity (eq. 16a);
        0 when the pair stays bound.
    e_n : float
        v_f / v_i, speeds at delta = 0 at the first contact and the first
        separation (eq. 18b); 0 if the pair never leaves contact.
    eps_i, eps_o : float
        Pull-in v_i/v_inf (eq. 17b) and pull-off v_f^inf/v_f (eq. 19b;
        0 when the pair does not escape). ``e = eps_o * e_n * eps_i``.
    stuck : bool
        True when the pair stays bound forever (in contact or in the adhesion
        range).
    dmax : float
        Largest overlap reached up to t_end (the limit, for an asymptotic
        approach).
    v_i, v_f, v_inf, v_f_inf : float
        Speeds at first contact, first separation, initial and final at
        infinity (v_f, v_f_inf are 0 when they do not exist).
    t_contact : float
        Duration of the first contact (inf if it never ends).
    delta_c : float or None
        For a stuck pair, the overlap where it first stops while moving
        outward (eqs. 33, 37; negative if it first stops in the adhesion
        range); None if it does not stick.
    events : list of (t, kind, delta, ddelta)
        Branch switches and turning points, see the module docstring.
    t_end : float
        Time up to which the trajectory is known (inf when the final piece is
        a closed form valid forever).
    t_last : float
        Time of the last event at a finite time (always finite): a natural
        end for plots, e.g. ``sample(np.linspace(0, 1.2 * c.t_last, n))``
        (clip to t_end when t_end is finite).
    """

    params: Params
    a12: float
    mr: float
    v_inf: float
    e: float = 0.0
    e_n: float = 0.0
    eps_i: float = 1.0
    eps_o: float = 0.0
    stuck: bool = False
    dmax: float = 0.0
    v_i: float = 0.0
    v_f: float = 0.0
    v_f_inf: float = 0.0
    t_contact: float = _INF
    delta_c: float | None = None
    events: list = field(default_factory=list)
    t_end: float = _INF
    t_last: float = 0.0
    _t_touch: float = field(default=_INF, repr=False)
    _segs: list | None = field(default=None, repr=False)

    def sample(self, t):
        """Exact delta(t), ddelta(t) = d delta/dt and normal force f(t) (> 0 repulsive).

        Needs ``record=True``. ``t`` scalar or array, 0 <= t <= t_end.
        """
        if self._segs is None:
            raise ValueError("sample() needs collide(..., record=True)")
        t = np.asarray(t, dtype=float)
        if np.any(t < 0) or np.any(t > self.t_end):
            raise ValueError(
                f"t must lie in [0, t_end = {self.t_end!r}]; pass t_max to collide() "
                "to record a bound pair further"
            )
        starts = np.array([s[0] for s in self._segs])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        x = np.empty(t.shape)
        v = np.empty(t.shape)
        f = np.empty(t.shape)
        p = self.params
        for i in np.unique(idx):
            sel = idx == i
            t0, x0, v0, ode, branch = self._segs[i][:5]
            xi, vi = ode.xv(x0, v0, t[sel] - t0)
            fi = ode.force(xi, vi)
            if branch in ("load1", "loadp", "k2", "tensile"):
                # contact means delta > 0 (docs/model.md sec. 4-6); at the end points
                # delta = 0 use the non-contact law (jump-in: 0 before first touch)
                out = xi <= 0.0
                if np.any(out):
                    if p.adhesion == "none":
                        fo = 0.0
                    else:
                        fo = -p.fa - p.kca * xi[out]
                        if p.adhesion == "jumpin":
                            fo = np.where(t[sel][out] > self._t_touch, fo, 0.0)
                    fi = np.where(out, 0.0, fi)
                    fi[out] = fo
            x[sel], v[sel], f[sel] = xi, vi, fi
        if t.ndim == 0:
            return float(x), float(v), float(f)
        return x, v, f

    def energy(self, t):
        """Kinetic and recoverable potential energy at t (docs/model.md sec. 7).

        Potential: ``0.5 k2 (delta - delta0)^2`` in contact, with k2, delta0
        of the history at t (on loading dmax = delta, on the tensile branch
        the lowered dmax), plus the adhesion potential
        ``U(delta) = -fa (delta - delta_a) - kca (delta^2 - delta_a^2)/2`` for
        delta_a < delta <= 0 and ``U(0) - fa delta`` for delta > 0 (when the
        adhesion acts). Returns ``(kinetic, potential)``.
        """
        if self._segs is None:
            raise ValueError("energy() needs collide(..., record=True)")
        t = np.asarray(t, dtype=float)
        x, v, _ = self.sample(t)
        x = np.asarray(x, dtype=float)
        v = np.asarray(v, dtype=float)
        kin = 0.5 * self.mr * v * v
        p = self.params
        law = _Law(p, self.a12, self.mr)
        starts = np.array([s[0] for s in self._segs])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        pot = np.zeros(np.shape(x))
        for i in np.unique(idx):
            sel = idx == i
            branch, dmax, adh = self._segs[i][4], self._segs[i][5], self._segs[i][6]
            xi = x[sel]
            if branch in ("load1", "loadp", "k2", "tensile"):
                if branch in ("load1", "loadp"):
                    dm = xi
                elif branch == "k2":
                    dm = np.full(xi.shape, dmax)
                else:
                    dm = dmax_from_tensile(p, xi, law.dp)
                k2, d0 = _k2_arrays(law, dm)
                pc = 0.5 * k2 * (xi - d0) ** 2
                if adh:
                    pc = pc + law.U0 - p.fa * xi
                out = xi <= 0.0  # end points delta = 0: non-contact law
                if np.any(out):
                    pc = np.where(out, 0.0, pc)
                    if adh:
                        u0 = np.full(xi.shape, law.U0)
                        if p.adhesion == "jumpin":
                            u0 = np.where(t[sel] > self._t_touch, u0, 0.0)
                        pc = np.where(out, u0, pc)
                pot[sel] = pc
            elif branch == "ramp":
                pot[sel] = -p.fa * (xi - law.da) - 0.5 * p.kca * (xi * xi - law.da ** 2)
        if t.ndim == 0:
            return float(kin), float(pot)
        return kin, pot


# ======================================================================
# Driver
# ======================================================================
def collide(params, a12, mr, v_inf, *, t_max=None, record=False, max_events=10000):
    """Solve one head-on pair collision exactly (docs/model.md secs. 4-6).

    The pair starts at delta = delta_a (reversible adhesion) or delta = 0
    (none, jump-in) approaching at ``v_inf`` (no force acts farther out) and
    is followed event by event until its fate is decided: it escapes (final
    free flight), it stays on one contact branch forever, or it is bound in
    the adhesion range.

    Parameters
    ----------
    params : Params
        Contact parameters (any damping, unloading rule and adhesion mode).
    a12 : float
        Reduced radius 2 a1 a2/(a1 + a2), distance (see :func:`pair_geometry`).
    mr : float
        Reduced mass m1 m2/(m1 + m2) (m1 for a frozen partner), mass.
    v_inf : float
        Approach speed at infinite separation, > 0, distance/time.
    t_max : float, optional
        Time limit. If the outcome is not decided by then, RuntimeError. With
        ``record=True`` a bound pair is followed up to t_max so that
        :meth:`Collision.sample` covers [0, t_max].
    record : bool
        Store the closed-form pieces for :meth:`Collision.sample` and
        :meth:`Collision.energy`.
    max_events : int
        Guard against endless event sequences (RuntimeError).

    Returns
    -------
    Collision
    """
    if not isinstance(params, Params):
        raise ValueError(f"params ({params!r}) must be a mesocontact Params")
    for name, val in (("a12", a12), ("mr", mr), ("v_inf", v_inf)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)) \
                or not math.isfinite(float(val)) or not float(val) > 0.0:
            raise ValueError(f"{name} ({val!r}) must be a finite number > 0")
    if t_max is not None and not (float(t_max) > 0.0):
        raise ValueError(f"t_max ({t_max!r}) must be > 0")
    a12, mr, v_inf = float(a12), float(mr), float(v_inf)
    p = params
    law = _Law(p, a12, mr)
    res = Collision(params=p, a12=a12, mr=mr, v_inf=v_inf, _segs=[] if record else None)
    ev = res.events
    adh_on = p.adhesion != "none"

    # state
    t = 0.0
    if p.adhesion == "reversible":
        x, v, branch = law.da, v_inf, "ramp"
    else:
        x, v, branch = 0.0, v_inf, "contact"
    ev.append((0.0, "start", x, v))
    dmax = 0.0
    touched = False
    first_contact = True
    first_sep_done = False
    t_first_contact = None
    decided = False
    n_ev = 0
    n_after = 0
    horizon = _INF if t_max is None else float(t_max)
    e_tol = 1e-12 * (0.5 * mr * v_inf * v_inf + abs(law.U0))

    def push(ode, t0, x0, v0, br, dm, adh):
        if res._segs is not None:
            res._segs.append((t0, x0, v0, ode, br, dm, adh))

    while True:
        n_ev += 1
        if n_ev > max_events:
            raise RuntimeError(
                f"collide: more than max_events={max_events} events without a final state "
                f"(t = {t!r}, branch {branch!r}); raise max_events or check the parameters; "
                f"last events: {ev[-6:]}"
            )
        if decided:
            n_after += 1
            if res.delta_c is not None and (
                res._segs is None  # nothing to record: the outcome is known
                or (t_max is None and n_after > _RECORD_AFTER_BOUND)
                or (t_max is not None and t >= horizon)
            ):
                res.t_end = t
                break
        if not decided and branch in ("load1", "loadp", "k2", "tensile", "separation"):
            # rigorous bound test (module docstring, (iii))
            sep = branch == "separation"  # at delta = 0 the history is gone
            dm = 0.0 if sep else dmax
            E = law.energy(x, v, dm, "k2" if sep else branch, touched)
            if E < law.escape_energy(dm, touched) - e_tol:
                decided = True
                res.stuck = True
                ev.append((t, "bound", x, v))
        if not decided and t > horizon:
            raise RuntimeError(
                f"collide: outcome not decided by t_max = {t_max!r} "
                f"(branch {branch!r} at t = {t!r}); increase t_max"
            )

        # ----------------------------------------------- instantaneous switches
        if branch == "contact":  # delta = 0 moving inward
            ev.append((t, "contact", 0.0, v))
            if first_contact:
                first_contact = False
                res.v_i = v
                t_first_contact = t
                res._t_touch = t
            touched = True
            dmax = 0.0
            branch = "load1"
            continue
        if branch == "separation":  # delta = 0 moving outward
            ev.append((t, "separation", 0.0, v))
            dmax = 0.0
            if not first_sep_done:
                first_sep_done = True
                res.v_f = -v
                res.t_contact = t - t_first_contact
            if not adh_on:
                branch = "final_free"
            else:
                branch = "ramp"
            continue
        if branch == "final_free":
            ode = law.ode("free")
            push(ode, t, x, v, "free", 0.0, False)
            res.v_f_inf = -v
            res.stuck = False
            res.t_end = _INF
            break

        # ----------------------------------------------- continuous pieces
        ode = law.ode(branch, dmax)
        if branch == "ramp":
            lo, hi = law.da, 0.0
        elif branch == "load1":
            lo, hi = -_INF, law.dp
        elif branch == "loadp":
            lo, hi = -_INF, _INF
        elif branch == "k2":
            _, _, dmin = law.k2_line(dmax)
            lo, hi = (dmin if dmin > 0.0 else 0.0), dmax
        elif branch == "tensile":
            lo, hi = 0.0, _INF
        else:  # pragma: no cover
            raise AssertionError(branch)
        tau, kind, xn, vn = _next_event(ode, x, v, lo, hi)
        push(ode, t, x, v, branch, dmax, adh_on and (branch != "ramp" or touched))

        if kind == "none":
            # asymptotic approach without further events: final
            if branch == "ramp":  # pragma: no cover - ramp always turns or exits
                raise AssertionError("ramp without event")
            res.stuck = True
            res.dmax = max(res.dmax, xn if branch in ("load1", "loadp") else dmax)
            if res.delta_c is None:
                res.delta_c = xn
            ev.append((_INF, "stuck", xn, 0.0))
            res.t_end = _INF
            break
        t_new = t + tau
        if kind in ("hi", "lo") and vn == 0.0:
            kind = "turn"  # arrived exactly at a boundary with zero speed
        if branch == "ramp":
            if kind == "hi":
                t, x, v, branch = t_new, 0.0, vn, "contact"
            elif kind == "lo":
                t, x, v = t_new, law.da, vn
                ev.append((t, "escape", x, v))
                touched = False
                res.v_f_inf = -v
                ode = law.ode("free")
                push(ode, t, x, v, "free", 0.0, False)
                res.stuck = False
                res.t_end = _INF
                break
            else:  # turn: bound for good (module docstring, (ii))
                t, x, v = t_new, xn, 0.0
                ev.append((t, "ramp_turn", x, v))
                decided = True
                res.stuck = True
                if res.delta_c is None:
                    res.delta_c = x
        elif branch in ("load1", "loadp"):
            if kind == "hi":  # reached delta_p on k1
                t, x, v, branch = t_new, law.dp, vn, "loadp"
                ev.append((t, "plastic_limit", x, v))
            else:  # turn: end of loading
                t, x, v = t_new, xn, 0.0
                dmax = x
                res.dmax = max(res.dmax, dmax)
                ev.append((t, "max", x, v))
                branch = "k2"
        elif branch == "k2":
            if kind == "turn":
                # a half oscillation inside the branch repeats forever (stuck);
                # the piece just pushed is the closed form for all later times
                if res.delta_c is None:
                    moving_down = ode.accel(x, v) < 0.0 if v == 0.0 else v < 0.0
                    res.delta_c = xn if moving_down else x
                res.stuck = True
                ev.append((t_new, "stuck", xn, 0.0))
                res.t_end = _INF
                break
            if kind == "hi":  # reached dmax inward: load again
                t, x, v = t_new, dmax, vn
                ev.append((t, "reload", x, v))
                branch = "load1" if dmax < law.dp else "loadp"
            else:  # reached delta_min (or 0 when delta_min = 0) outward
                t, x, v = t_new, lo, vn
                if lo > 0.0:
                    ev.append((t, "tensile", x, v))
                    branch = "tensile"
                else:
                    x = 0.0
                    branch = "separation"
        elif branch == "tensile":
            if kind == "lo":
                t, x, v, branch = t_new, 0.0, vn, "separation"
            else:  # turning point on the tensile line: lower dmax, reload on new k2
                t, x, v = t_new, xn, 0.0
                if res.delta_c is None:
                    res.delta_c = x
                dmax = float(dmax_from_tensile(p, x, law.dp))
                ev.append((t, "tensile_turn", x, v))
                branch = "k2" if dmax > 0.0 else "load1"  # at delta = 0: fresh loading

    # ---------------------------------------------------------- summary
    res.t_last = max(te for te, _, _, _ in ev if math.isfinite(te))
    res.eps_i = res.v_i / v_inf
    res.e_n = res.v_f / res.v_i if res.v_i > 0 else 0.0
    if res.stuck:
        res.e = 0.0
        res.eps_o = 0.0
        res.v_f_inf = 0.0
    else:
        res.e = res.v_f_inf / v_inf
        res.eps_o = res.v_f_inf / res.v_f if res.v_f > 0 else 0.0
        res.delta_c = None
    return res


def pair_geometry(radius1, radius2=None, *, density1=None, density2=None, mass1=None,
                  mass2=None, frozen=False):
    """Reduced radius and reduced mass ``(a12, mr)`` of two spheres.

    Parameters
    ----------
    radius1, radius2 : float
        Radii (distance). ``radius2=None`` means equal to radius1;
        ``radius2=inf`` is a flat wall (a12 = 2 radius1).
    density1, density2 : float, optional
        Densities (mass/distance^3) giving m = 4/3 pi a^3 rho; density2
        defaults to density1.
    mass1, mass2 : float, optional
        Masses, instead of densities.
    frozen : bool
        The partner does not move (fixed substrate grain): mr = m1.
    """
    a1 = float(radius1)
    a2 = a1 if radius2 is None else float(radius2)
    if not (a1 > 0 and a2 > 0):
        raise ValueError(f"radii ({radius1!r}, {radius2!r}) must be > 0")
    a12 = reduced_radius(a1, a2)
    if mass1 is None:
        if density1 is None:
            raise ValueError("give density1 (and optionally density2) or mass1 (and mass2)")
        mass1 = sphere_mass(a1, float(density1))
    if frozen or math.isinf(a2):
        return a12, float(mass1)
    if mass2 is None:
        rho2 = density1 if density2 is None else density2
        if rho2 is None:
            mass2 = mass1 if radius2 is None else None
            if mass2 is None:
                raise ValueError("give mass2 or density2 for the second sphere")
        else:
            mass2 = sphere_mass(a2, float(rho2))
    return a12, reduced_mass(float(mass1), float(mass2))


def collide_spheres(params, v_inf, radius1, radius2=None, *, density1=None, density2=None,
                    mass1=None, mass2=None, frozen=False, **kw):
    """:func:`collide` for two spheres given by radii and densities or masses.

    See :func:`pair_geometry` for the geometry arguments; ``kw`` goes to
    :func:`collide`.
    """
    a12, mr = pair_geometry(radius1, radius2, density1=density1, density2=density2,
                            mass1=mass1, mass2=mass2, frozen=frozen)
    return collide(params, a12, mr, v_inf, **kw)
