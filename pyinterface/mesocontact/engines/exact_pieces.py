"""The exact solver's pieces: each branch of the law as a linear ODE solved in closed form.

:mod:`mesocontact.engines.exact` follows a collision from piece to piece; here
are the pieces it is made of (the branch table is in its docstring):

- :class:`_Lin`: ``m x'' + g x' + k x = F`` with constant coefficients (any
  sign of k), its solution, first turning point and limit;
- :func:`_next_event`: the first crossing of a branch boundary, or turning
  point, on a monotone piece (``brentq`` on a bracket with exactly one root);
- :class:`_Law`: the force law's constants for one pair (docs/model.md secs. 2,
  4), the ODE of each branch, its energy and the energy needed to escape;
- :func:`dmax_from_tensile`: the history overlap after the tensile branch.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..params import Params

_EPS = np.finfo(float).eps
_INF = math.inf


# ======================================================================
# Closed-form linear ODE:  m x'' + g x' + k x = F
# ======================================================================
class _Lin:
    """m x'' + g x' + k x = F with constant coefficients, any sign of k."""

    __slots__ = ("m", "g", "k", "F", "a", "w2", "kind", "w", "s", "c", "r1", "r2")

    def __init__(self, m, g, k, F):
        self.m, self.g, self.k, self.F = float(m), float(g), float(k), float(F)
        self.a = self.g / (2.0 * self.m)  # alpha
        self.w2 = self.k / self.m  # omega0^2, any sign
        if self.k == 0.0:
            self.kind = "k0"
            return
        self.c = self.F / self.k
        disc = self.a * self.a - self.w2
        if disc < 0.0:
            self.kind = "osc"
            self.w = math.sqrt(-disc)
        elif disc > 0.0:
            self.kind = "exp"
            self.s = math.sqrt(disc)
            self.r1 = -self.w2 / (self.a + self.s)  # = s - alpha without cancellation
            self.r2 = -(self.a + self.s)
        else:
            self.kind = "crit"

    # -- solution ------------------------------------------------------
    def xv(self, x0, v0, tau):
        """Position and velocity after time tau (scalar or array)."""
        tau = np.asarray(tau, dtype=float)
        if self.kind == "k0":
            if self.g > 0.0:
                b = self.g / self.m
                u = self.F / self.g
                e = np.exp(-b * tau)
                x = x0 + u * tau + (v0 - u) * (-np.expm1(-b * tau)) / b
                v = u + (v0 - u) * e
            else:
                x = x0 + v0 * tau + 0.5 * self.F / self.m * tau * tau
                v = v0 + self.F / self.m * tau
            return x, v
        y0 = x0 - self.c
        if self.kind == "osc":
            E = np.exp(-self.a * tau)
            C = E * np.cos(self.w * tau)
            S = E * np.sin(self.w * tau) / self.w
        elif self.kind == "exp":
            e1 = np.exp(self.r1 * tau)
            e2 = np.exp(self.r2 * tau)
            C = 0.5 * (e1 + e2)
            st = 2.0 * self.s * tau
            with np.errstate(over="ignore", invalid="ignore"):
                S = np.where(st < 1.0, e2 * np.expm1(np.minimum(st, 1.0)), e1 - e2) / (2.0 * self.s)
        else:
            E = np.exp(-self.a * tau)
            C = E
            S = tau * E
        x = self.c + y0 * C + (v0 + self.a * y0) * S
        v = v0 * C - (self.w2 * y0 + self.a * v0) * S
        return x, v

    def force(self, x, v):
        """f = k x + g v - F (positive repulsive); m x'' = -f."""
        return self.k * x + self.g * v - self.F

    def accel(self, x, v):
        return (self.F - self.k * x - self.g * v) / self.m

    # -- first turning point ---------------------------------------------
    def t_turn(self, x0, v0):
        """First tau > 0 with x'(tau) = 0; inf if there is none."""
        if self.kind == "k0":
            if self.g > 0.0:
                u = self.F / self.g
                if u == 0.0 or v0 == 0.0 or -v0 / u <= 0.0:
                    return _INF
                return math.log1p(-v0 / u) / (self.g / self.m)
            if self.F == 0.0 or v0 == 0.0 or v0 * self.F > 0.0:
                return _INF
            return -self.m * v0 / self.F
        y0 = x0 - self.c
        Q = self.w2 * y0 + self.a * v0
        if self.kind == "osc":
            if v0 == 0.0:
                return math.pi / self.w
            th = math.atan2(v0 * self.w, Q) % math.pi
            if th <= 0.0:
                th = math.pi
            return th / self.w
        if v0 == 0.0 or Q == 0.0:
            return _INF
        if self.kind == "crit":
            t = v0 / Q
            return t if t > 0.0 else _INF
        z = v0 * self.s / Q
        if 0.0 < z < 1.0:
            return math.atanh(z) / self.s
        return _INF

    def x_turn(self, x0, v0, tau):
        """Position at the turning point tau = t_turn (exact for g = 0)."""
        if self.g == 0.0:
            if self.kind == "k0":
                return x0 - 0.5 * self.m * v0 * v0 / self.F
            y0 = x0 - self.c
            if self.k > 0.0:
                R = math.sqrt(y0 * y0 + v0 * v0 / self.w2)
                return self.c + math.copysign(R, v0 if v0 != 0.0 else -y0)
            arg = y0 * y0 + v0 * v0 / self.w2  # w2 < 0: y^2 - v^2/|w2|
            return self.c + math.copysign(math.sqrt(max(arg, 0.0)), y0)
        return float(self.xv(x0, v0, tau)[0])

    def limit(self, x0, v0):
        """lim x(tau) for tau -> inf along a piece without turning point."""
        if self.kind == "k0":
            if self.F != 0.0:
                return math.copysign(_INF, self.F)
            if self.g > 0.0:
                return x0 + v0 * self.m / self.g
            return math.copysign(_INF, v0) if v0 != 0.0 else x0
        if self.k > 0.0:
            return self.c  # over- or critically damped approach
        y0 = x0 - self.c
        grow = v0 - self.r2 * y0
        if grow == 0.0:
            return self.c
        return math.copysign(_INF, grow)

    def timescale(self):
        r = abs(self.w2) ** 0.5 + self.a
        if r == 0.0:
            return 1.0
        return 1.0 / r

    def v_at(self, x0, v0, X, tau, direction):
        """Speed (signed) on arrival at X after tau."""
        if self.g == 0.0:
            if self.kind == "k0":
                v2 = v0 * v0 + 2.0 * self.F / self.m * (X - x0)
            else:
                v2 = v0 * v0 - self.w2 * (X - x0) * (X + x0 - 2.0 * self.c)
            return math.copysign(math.sqrt(max(v2, 0.0)), direction)
        return float(self.xv(x0, v0, tau)[1])


def _next_event(ode, x0, v0, lo, hi):
    """First event of a monotone piece starting at (x0, v0).

    Returns ``(tau, kind, x, v)`` with kind in {"lo", "hi", "turn", "none"}:
    arrival at ``lo`` moving down, at ``hi`` moving up, a turning point, or
    nothing ever (tau = inf). ``lo``/``hi`` may be -inf/inf.
    """
    if v0 != 0.0:
        direction = 1.0 if v0 > 0.0 else -1.0
    else:
        acc = ode.accel(x0, v0)
        if acc == 0.0:
            return _INF, "none", x0, 0.0
        direction = 1.0 if acc > 0.0 else -1.0
    X = hi if direction > 0 else lo
    T = ode.t_turn(x0, v0)
    if math.isfinite(T):
        xT = ode.x_turn(x0, v0, T)
        reach = math.isfinite(X) and ((xT >= X) if direction > 0 else (xT <= X))
        if not reach:
            return T, "turn", xT, 0.0
        if xT == X:
            return T, ("hi" if direction > 0 else "lo"), X, 0.0
    else:
        xL = ode.limit(x0, v0)
        reach = math.isfinite(X) and ((xL > X) if direction > 0 else (xL < X))
        if not reach:
            return _INF, "none", xL, 0.0
        T = ode.timescale()
        for _ in range(2000):
            if (ode.xv(x0, v0, T)[0] - X) * direction >= 0.0:
                break
            T *= 2.0
        else:  # pragma: no cover - guarded by the limit test above
            raise RuntimeError("collide: could not bracket a branch crossing")
    fun = lambda t: float(ode.xv(x0, v0, t)[0]) - X  # noqa: E731
    fT = fun(T)
    if fT == 0.0 or (fT > 0.0) == (fun(0.0) > 0.0):
        # the turning point lies on the boundary within round-off
        return T, ("hi" if direction > 0 else "lo"), X, 0.0
    tau = brentq(fun, 0.0, T, xtol=1e-300, rtol=4.0 * _EPS, maxiter=400)
    v = ode.v_at(x0, v0, X, tau, direction)
    return tau, ("hi" if direction > 0 else "lo"), X, v


# ======================================================================
# The contact law pieces (docs/model.md sec. 4)
# ======================================================================
def dmax_from_tensile(params, delta, delta_p):
    """History overlap after the tensile branch, docs/model.md sec. 4 step 4.

    The dmax whose minimum-force overlap delta_min(dmax) (eq. 9) equals
    ``delta`` (0 < delta). Linear rule: the closed form
    ``(delta + sqrt(delta^2 + 4 delta delta_p (k1 + kc)/(kp - k1)))/2``;
    sqrt rule: ``s^2 delta_p`` with s the positive root of
    ``eta s^3 - eta y s - (1 + beta) y = 0``, y = delta/delta_p (Newton from
    above on the convex cubic, which converges monotonically). Vectorised.
    """
    delta = np.asarray(delta, dtype=float)
    p = params
    if p.elastic:
        return np.zeros_like(delta)
    if p.unloading == "linear":
        return 0.5 * (delta + np.sqrt(delta * delta + 4.0 * delta * delta_p * (p.k1 + p.kc) / (p.kp - p.k1)))
    eta, beta = p.eta, p.beta
    y = delta / delta_p
    s = np.sqrt(y) + np.cbrt((1.0 + beta) * y / eta)  # f(s) >= 0 here
    for _ in range(200):
        f = eta * s * s * s - eta * y * s - (1.0 + beta) * y
        fp = 3.0 * eta * s * s - eta * y
        with np.errstate(invalid="ignore", divide="ignore"):
            ds = np.where(fp > 0, f / fp, 0.0)
        s_new = np.maximum(s - ds, np.sqrt(y))
        if np.all(np.abs(s_new - s) <= 2 * _EPS * np.abs(s)):
            s = s_new
            break
        s = s_new
    return s * s * delta_p


class _Law:
    """Per-pair constants of the force law for given a12 (docs/model.md secs. 2, 4)."""

    def __init__(self, p: Params, a12, mr):
        self.p = p
        self.mr = float(mr)
        self.dp = float(p.delta_p(a12))  # inf when elastic
        self.dp0 = float(p.delta_p0(a12))
        self.da = p.delta_a  # 0 for none
        self.fc = p.fa if p.adhesion != "none" else 0.0
        self.g = p.damping
        self.dp0_line = (1.0 - p.k1 / p.kp) * self.dp if not p.elastic else 0.0
        # adhesion potential at contact, U(0) = -fa^2 / (2 kca) (docs/model.md sec. 7)
        self.U0 = -0.5 * p.fa * p.fa / p.kca if p.adhesion != "none" else 0.0

    def k2_line(self, dmax):
        """(k2, delta0, delta_min) for a fixed dmax (docs/model.md sec. 4 step 2)."""
        p = self.p
        if p.elastic:
            return p.k1, 0.0, 0.0
        d = min(dmax, self.dp)
        r = d / self.dp
        s = math.sqrt(r) if p.unloading == "sqrt" else r
        k2 = p.k1 + (p.kp - p.k1) * s
        d0 = (1.0 - p.k1 / k2) * d
        dmin = k2 * d0 / (k2 + p.kc)
        return k2, d0, dmin

    def energy(self, x, v, dmax, branch, touched):
        """Lyapunov energy E = K + U (docs/model.md sec. 7) of a state."""
        p = self.p
        E = 0.5 * self.mr * v * v
        adh = p.adhesion != "none" and (touched or p.adhesion == "reversible")
        if x > 0.0:
            if branch in ("load1", "loadp"):
                d = max(dmax, x)
            elif branch == "tensile":
                d = float(dmax_from_tensile(p, x, self.dp))
            else:
                d = dmax
            k2, d0, _ = self.k2_line(d)
            E += 0.5 * k2 * (x - d0) ** 2
            if adh:
                E += self.U0 - p.fa * x
        elif adh and x > self.da:
            E += -p.fa * (x - self.da) - 0.5 * p.kca * (x * x - self.da ** 2)
        return E

    def escape_energy(self, dmax, touched):
        """Smallest E from which a contact with history dmax can still escape.

        Separating needs E >= U(0) + (kc/2) delta_min^2 (k2 + kc)/k2 (the
        energy the k2 and tensile branches take from delta_min(dmax) to 0;
        this threshold only grows on loading and k2 while E never grows),
        and leaving the adhesion range needs E >= 0 (U(delta_a) = 0).
        """
        p = self.p
        k2, _, dmin = self.k2_line(dmax)
        thr = 0.5 * p.kc * dmin * dmin * (k2 + p.kc) / k2
        if p.adhesion != "none" and (touched or p.adhesion == "reversible"):
            return max(thr + self.U0, 0.0)
        return thr

    def ode(self, branch, dmax=0.0):
        p, m = self.p, self.mr
        if branch == "free":
            return _Lin(m, 0.0, 0.0, 0.0)
        if branch == "ramp":
            return _Lin(m, 0.0, -p.kca, p.fa)
        if branch == "load1":
            return _Lin(m, self.g, p.k1, self.fc)
        if branch == "loadp":
            return _Lin(m, self.g, p.kp, p.kp * self.dp0_line + self.fc)
        if branch == "k2":
            k2, d0, _ = self.k2_line(dmax)
            return _Lin(m, self.g, k2, k2 * d0 + self.fc)
        if branch == "tensile":
            return _Lin(m, self.g, -p.kc, self.fc)
        raise AssertionError(branch)


def _k2_arrays(law, dmax):
    p = law.p
    dmax = np.asarray(dmax, dtype=float)
    if p.elastic:
        return np.full(dmax.shape, p.k1), np.zeros(dmax.shape)
    d = np.minimum(dmax, law.dp)
    r = d / law.dp
    s = np.sqrt(r) if p.unloading == "sqrt" else r
    k2 = p.k1 + (p.kp - p.k1) * s
    return k2, (1.0 - p.k1 / k2) * d
