"""Contact parameters of the adhesive elasto-plastic (Luding) contact model.

One :class:`Params` object holds the coefficients of one type pair, exactly as
``pair_coeff I J ...`` of ``pair_style gran/luding`` takes them, validated with
the same rules (``docs/model.md`` sec. 2). It also provides the derived
per-contact quantities of the paper (Singh, Magnanimo & Luding, "Mesoscale
contact models for sticky particles", eqs. 4, 11-13, 20, 25, B.3) and the
helpers a user needs to set up a simulation (contact time, time step).

Units are whatever consistent set the user works in (LAMMPS ``si`` in the
examples): stiffnesses force/distance, ``damping`` and ``gamma_t``
force*time/distance, ``fa`` force, lengths distance, masses mass.

Optional tangential friction (``pair_coeff ... tangential kt mu gamma_t``):
a linear tangential spring ``kt`` with damping ``gamma_t`` and the
adhesion-shifted Coulomb limit ``|f_t| <= mu (f_hys + kc delta)``
(:func:`mesocontact.law.tangential_force`). Off unless all three of ``kt``,
``mu``, ``gamma_t`` are given.

Optional rolling and twisting resistance (``pair_coeff ... rolling kr mu_r
gamma_r`` and ``twisting ko mu_o gamma_o``, docs/model.md sec. 12), only
together with tangential friction: springs on the relative rotation of the
two grains, limited by ``mu_r`` and ``mu_o`` times the same adhesion-shifted
load (:func:`mesocontact.law.resistance_torques`). Each is off unless all
three of its numbers are given.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace

import numpy as np

__all__ = [
    "Params",
    "reduced_radius",
    "reduced_mass",
    "REFERENCE_RADIUS",
    "REFERENCE_DENSITY",
    "ADVISED_DT_FRACTION",
    "RECOMMENDED_DT_FRACTION",
]

#: Grain radius of the paper's reference set (m), docs/model.md sec. 9.
REFERENCE_RADIUS = 1.1e-3
#: Grain density of the paper's reference set (kg/m^3), docs/model.md sec. 9.
REFERENCE_DENSITY = 2000.0

#: LAMMPS warns when dt exceeds this fraction of the shortest contact time
#: (``UNSAFE_DT_FRACTION`` in lammps_src), docs/model.md sec. 14.1.
ADVISED_DT_FRACTION = 1.0 / 20.0
#: The time step LAMMPS and :meth:`Params.recommended_dt` recommend, as a
#: fraction of the shortest contact time (``RECOMMENDED_DT_FRACTION``).
RECOMMENDED_DT_FRACTION = 1.0 / 50.0

_UNLOADING = ("linear", "sqrt")
_ADHESION = ("none", "reversible", "jumpin")
# the optional resistances of docs/model.md sec. 12: (name, (stiffness, limit
# coefficient, damping)), in the order pair_coeff writes them
_RESISTANCES = (("rolling resistance", ("kr", "mu_r", "gamma_r")),
                ("twisting resistance", ("ko", "mu_o", "gamma_o")))


def _number(name, value):
    """Return ``value`` as a finite float, or raise ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} ({value!r}) must be a finite real number, "
            f"not {type(value).__name__}"
        )
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} ({value!r}) must be a finite real number")
    return x


def _is_array(*xs):
    return any(isinstance(x, np.ndarray) for x in xs)


def _positive(name, value, allow_inf=False):
    """Check a per-contact quantity (mr, a12, a radius, a mass, a density;
    a scalar or an array): every value > 0 and finite (or +inf where a
    partner may be a wall or a frozen grain), else ValueError naming it."""
    if _is_array(value):
        x = np.asarray(value, dtype=float)
        bad = ~(x > 0.0) | (np.isinf(x) & (not allow_inf))
        if bad.any():
            raise ValueError(f"{name} must be > 0 and {'not NaN' if allow_inf else 'finite'} "
                             f"everywhere; found {float(x[bad].flat[0])!r}")
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} ({value!r}) must be a real number, not {type(value).__name__}")
    x = float(value)
    if not (x > 0.0) or (math.isinf(x) and not allow_inf):
        rule = "> 0 (inf for a wall or a frozen partner)" if allow_inf else "finite and > 0"
        raise ValueError(f"{name} ({value!r}) must be {rule}")
    return value


def _verlet_limit(k, gamma, m):
    """Stability limit of velocity Verlet for a spring k with dashpot gamma on mass m.

    ``dt < 4 / (c + sqrt(c^2 + 4 omega^2))`` with ``omega^2 = k/m``, ``c =
    gamma/m`` (docs/model.md sec. 14.3), k > 0. Broadcasts over ``m``.
    """
    c, w2 = gamma / m, k / m
    if _is_array(m):
        return 4.0 / (c + np.sqrt(c * c + 4.0 * w2))
    return 4.0 / (c + math.sqrt(c * c + 4.0 * w2))


def _harmonic(a, b):
    """Harmonic mean ``2ab/(a+b)``; 0 if either is 0 (docs/model.md sec. 2.2)."""
    if a == 0.0 or b == 0.0:
        return 0.0
    return 2.0 * a * b / (a + b)


@dataclass(frozen=True)
class Params:
    """Coefficients of one type pair of ``pair_style gran/luding``.

    Parameters
    ----------
    k1 : float
        Plastic (first) loading stiffness, force/distance, > 0.
    kp : float
        Maximal (limit) elastic stiffness, force/distance, >= k1.
        ``kp == k1`` gives a linear elastic contact.
    kc : float
        Tensile (adhesive) branch stiffness, force/distance, >= 0.
    phi_f : float
        Dimensionless plasticity depth, 0 < phi_f <= 1 (eq. 12).
    damping : float, optional
        Linear normal viscous damping gamma_n, force*time/distance, >= 0.
        Acts only for delta > 0 (docs/model.md sec. 6).
    unloading : {"linear", "sqrt"}, optional
        Interpolation of the un/reloading stiffness k2 with dmax: paper eq. 10
        (linear) or eq. 42 (sqrt).
    adhesion : {"none", "reversible", "jumpin"}, optional
        Non-contact adhesion (paper sec. 2.3, docs/model.md sec. 5).
    fa : float, optional
        Non-contact adhesion force at contact, force, >= 0. Only with adhesion.
    kca : float or None, optional
        Non-contact adhesion stiffness, force/distance, > 0. ``None`` means
        ``kca = kc`` when adhesion is on (the paper's choice); must be given
        explicitly if ``kc == 0``. Stored as ``None`` when adhesion is none.
    kt, mu, gamma_t : float or None, optional
        Tangential friction (``pair_coeff ... tangential kt mu gamma_t``):
        spring stiffness kt (force/distance, > 0), Coulomb coefficient mu
        (>= 0) and tangential viscous damping gamma_t (force*time/distance,
        >= 0, not mass-scaled, like ``damping``). Give all three or none
        (``None``: frictionless, the default).
    kr, mu_r, gamma_r : float or None, optional
        Rolling resistance (``pair_coeff ... rolling kr mu_r gamma_r``,
        docs/model.md sec. 12): stiffness kr of the rolling spring
        (force/distance, > 0; the spring is the rolling displacement
        ``a' theta``), coefficient mu_r of its limit ``mu_r (f_hys + kc
        delta)`` (>= 0, dimensionless; the torque limit is ``a' mu_r`` times
        the load) and damping gamma_r (force*time/distance, >= 0). All three
        or none (``None``: off, the default); needs tangential friction.
    ko, mu_o, gamma_o : float or None, optional
        Twisting resistance (``pair_coeff ... twisting ko mu_o gamma_o``),
        the same three numbers for the relative spin about the normal; all
        three or none; needs tangential friction.

    Raises
    ------
    ValueError
        With a message naming the parameter, its value and the rule.
    """

    k1: float
    kp: float
    kc: float
    phi_f: float
    damping: float = 0.0
    unloading: str = "linear"
    adhesion: str = "none"
    fa: float = 0.0
    kca: float | None = None
    kt: float | None = None
    mu: float | None = None
    gamma_t: float | None = None
    kr: float | None = None
    mu_r: float | None = None
    gamma_r: float | None = None
    ko: float | None = None
    mu_o: float | None = None
    gamma_o: float | None = None

    # ------------------------------------------------------------------ checks
    def __post_init__(self):
        s = object.__setattr__
        k1 = _number("k1", self.k1)
        kp = _number("kp", self.kp)
        kc = _number("kc", self.kc)
        phi_f = _number("phi_f", self.phi_f)
        damping = _number("damping", self.damping)
        fa = _number("fa", self.fa)
        if not k1 > 0.0:
            raise ValueError(f"k1 ({k1!r}) must be > 0")
        if not kp >= k1:
            raise ValueError(f"kp ({kp!r}) must be >= k1 ({k1!r})")
        if not kc >= 0.0:
            raise ValueError(f"kc ({kc!r}) must be >= 0")
        if not (0.0 < phi_f <= 1.0):
            raise ValueError(f"phi_f ({phi_f!r}) must satisfy 0 < phi_f <= 1")
        if not damping >= 0.0:
            raise ValueError(f"damping ({damping!r}) must be >= 0")
        if not isinstance(self.unloading, str) or self.unloading not in _UNLOADING:
            raise ValueError(
                f"unloading ({self.unloading!r}) must be one of {', '.join(_UNLOADING)}"
            )
        if not isinstance(self.adhesion, str) or self.adhesion not in _ADHESION:
            raise ValueError(
                f"adhesion ({self.adhesion!r}) must be one of {', '.join(_ADHESION)}"
            )
        if not fa >= 0.0:
            raise ValueError(f"fa ({fa!r}) must be >= 0")
        if self.adhesion == "none":
            if fa != 0.0:
                raise ValueError(
                    f"fa ({fa!r}) is given but adhesion is 'none'; "
                    "set adhesion='reversible' or 'jumpin', or fa=0"
                )
            if self.kca is not None:
                raise ValueError(
                    f"kca ({self.kca!r}) is given but adhesion is 'none'; "
                    "set adhesion='reversible' or 'jumpin', or kca=None"
                )
            kca = None
        else:
            if self.kca is None:
                if kc == 0.0:
                    raise ValueError(
                        f"kca (None) defaults to kc, but kc ({kc!r}) is 0: "
                        f"give kca > 0 explicitly with adhesion '{self.adhesion}'"
                    )
                kca = kc
            else:
                kca = _number("kca", self.kca)
                if not kca > 0.0:
                    raise ValueError(
                        f"kca ({kca!r}) must be > 0 with adhesion '{self.adhesion}'"
                    )
        s(self, "k1", k1)
        s(self, "kp", kp)
        s(self, "kc", kc)
        s(self, "phi_f", phi_f)
        s(self, "damping", damping)
        s(self, "fa", fa)
        s(self, "kca", kca)
        self._check_spring("tangential friction", ("kt", "mu", "gamma_t"),
                           "or none for a frictionless contact")
        for what, names in _RESISTANCES:
            if self._check_spring(what, names, "or none to leave it off") and self.kt is None:
                raise ValueError(
                    f"{what} ({', '.join(names)}) needs tangential friction: give kt, mu, "
                    "gamma_t too")

    def _check_spring(self, what, names, none_means):
        """Validate one optional (stiffness, coefficient, damping) triple; True if given."""
        given = [getattr(self, k) is not None for k in names]
        if not any(given):
            return False
        if not all(given):
            missing = ", ".join(k for k, g in zip(names, given) if not g)
            raise ValueError(
                f"{what} needs all of {', '.join(names)} (missing: {missing}); "
                f"give all three, {none_means}")
        k, mu, gamma = (_number(name, getattr(self, name)) for name in names)
        if not k > 0.0:
            raise ValueError(f"{names[0]} ({k!r}) must be > 0")
        if not mu >= 0.0:
            raise ValueError(f"{names[1]} ({mu!r}) must be >= 0")
        if not gamma >= 0.0:
            raise ValueError(f"{names[2]} ({gamma!r}) must be >= 0")
        for name, value in zip(names, (k, mu, gamma)):
            object.__setattr__(self, name, value)
        return True

    # -------------------------------------------------------------- reference
    @classmethod
    def reference(cls, **overrides):
        """The paper's reference set (docs/model.md sec. 9; paper figs. 5, 7, 9, 12).

        k1 = 100 N/m, kp = 500 N/m, kc = 100 N/m (eta = 4, beta = 1),
        phi_f = 0.05, no damping, no adhesion. Keyword ``overrides`` replace
        fields, e.g. ``Params.reference(damping=5e-3)`` or
        ``Params.reference(adhesion="reversible", fa=5e-7)``. Use with
        :data:`REFERENCE_RADIUS` (1.1e-3 m) and :data:`REFERENCE_DENSITY`
        (2000 kg/m^3).
        """
        kw = dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
        kw.update(overrides)
        return cls(**kw)

    # ------------------------------------------------------------ properties
    @property
    def eta(self):
        """Plasticity eta = (kp - k1) / k1 (eq. 25), dimensionless."""
        return (self.kp - self.k1) / self.k1

    @property
    def beta(self):
        """Adhesivity beta = kc / k1 (eq. 25), dimensionless."""
        return self.kc / self.k1

    @property
    def tangential(self):
        """``(kt, mu, gamma_t)`` if tangential friction is on, else ``None``."""
        if self.kt is None:
            return None
        return (self.kt, self.mu, self.gamma_t)

    @property
    def rolling(self):
        """``(kr, mu_r, gamma_r)`` if rolling resistance is on, else ``None``."""
        if self.kr is None:
            return None
        return (self.kr, self.mu_r, self.gamma_r)

    @property
    def twisting(self):
        """``(ko, mu_o, gamma_o)`` if twisting resistance is on, else ``None``."""
        if self.ko is None:
            return None
        return (self.ko, self.mu_o, self.gamma_o)

    @property
    def elastic(self):
        """True when kp == k1: linear elastic contact, no plasticity."""
        return self.kp == self.k1

    @property
    def delta_a(self):
        """Interaction range of non-contact adhesion delta_a = -fa/kca (<= 0), distance.

        0.0 when adhesion is none.
        """
        if self.adhesion == "none":
            return 0.0
        return -self.fa / self.kca

    # ------------------------------------------------------- derived per pair
    def delta_p0(self, a12):
        """Plastic deformation at the limit, delta_p0 = phi_f * a12 (eq. 12), distance.

        Parameters
        ----------
        a12 : float or ndarray
            Reduced radius 2 a1 a2 / (a1 + a2), distance.
        """
        return self.phi_f * _positive("a12", a12)

    def delta_p(self, a12):
        """Plastic flow limit overlap delta_p = kp/(kp-k1) * phi_f * a12 (eq. 11).

        Infinite (``math.inf``, or ``np.inf`` elementwise for arrays) when
        kp == k1. Units: distance.
        """
        _positive("a12", a12)
        if self.elastic:
            if _is_array(a12):
                return np.full(np.shape(a12), np.inf)
            return math.inf
        return self.kp / (self.kp - self.k1) * self.phi_f * a12

    def v_p(self, mr, a12):
        """Plastic limit velocity v_p = sqrt(k1/mr) * delta_p (eq. 13), distance/time.

        Parameters
        ----------
        mr : float or ndarray
            Reduced mass, mass.
        a12 : float or ndarray
            Reduced radius, distance.
        """
        _positive("mr", mr)
        return np.sqrt(self.k1 / mr) * self.delta_p(a12) if _is_array(mr, a12) \
            else math.sqrt(self.k1 / mr) * self.delta_p(a12)

    def v_f_a(self, mr):
        """Separation threshold v_f^a = fa / sqrt(mr kca) (eq. 20), distance/time.

        A pair leaving contact slower than this stays bound by non-contact
        adhesion. 0 when adhesion is none.
        """
        _positive("mr", mr)
        if self.adhesion == "none":
            return np.zeros(np.shape(mr)) if _is_array(mr) else 0.0
        if _is_array(mr):
            return self.fa / np.sqrt(mr * self.kca)
        return self.fa / math.sqrt(mr * self.kca)

    def _stiffness(self, branch):
        if isinstance(branch, str):
            if branch == "k1":
                return self.k1
            if branch == "kp":
                return self.kp
            raise ValueError(f"branch ({branch!r}) must be 'k1', 'kp' or a stiffness > 0")
        k = _number("branch", branch)
        if not k > 0.0:
            raise ValueError(f"branch ({branch!r}) must be 'k1', 'kp' or a stiffness > 0")
        return k

    def contact_time(self, mr, branch="k1"):
        """Half period of the damped oscillator, t_c = pi / omega (eq. 4), time.

        omega = sqrt(k/mr - (damping/(2 mr))^2) with k = k1, kp or the given
        stiffness. Returns ``inf`` when over-critically damped (omega^2 <= 0).

        Parameters
        ----------
        mr : float or ndarray
            Reduced mass, mass.
        branch : {"k1", "kp"} or float
            Which stiffness.
        """
        k = self._stiffness(branch)
        _positive("mr", mr)
        w2 = k / np.asarray(mr, dtype=float) - (self.damping / (2.0 * np.asarray(mr, dtype=float))) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            tc = np.where(w2 > 0.0, np.pi / np.sqrt(np.where(w2 > 0.0, w2, 1.0)), np.inf)
        if _is_array(mr):
            return tc
        return float(tc)

    # ------------------------------------------------------------- time step
    def _rotational_springs(self):
        """``(name, k, gamma)`` of the rolling and twisting springs that are on
        (docs/model.md sec. 12), for :meth:`time_scales` and
        :meth:`stability_limits`."""
        springs = []
        for name, spring in (("rolling", self.rolling), ("twisting", self.twisting)):
            if spring is not None:
                k, _, gamma = spring
                springs.append((name, k, gamma))
        return springs

    def time_scales(self, mr):
        """The time scales of the LAMMPS time-step check (docs/model.md sec. 14.1), time.

        A dict ``{what: time}`` for one contact of reduced mass ``mr``, the
        twin of ``Luding::shortest_contact_time`` (lammps_src/luding_coeffs.cpp):

        - ``pi sqrt(mr / k)``, k the largest of kp, kc and (with adhesion) kca;
        - ``pi mr / damping`` (damping > 0);
        - with friction ``pi sqrt(m_t / kt)`` and ``pi m_t / gamma_t``
          (gamma_t > 0), tangential mass ``m_t = mr / 3.5`` (solid spheres);
        - with rolling or twisting resistance ``pi sqrt(m_r / k)`` and
          ``pi m_r / gamma``, ``m_r = 0.4 mr``, for (kr, gamma_r) and (ko, gamma_o).

        Parameters
        ----------
        mr : float or ndarray
            Reduced mass, mass (``m_i`` against a frozen grain or a wall).
        """
        _positive("mr", mr)
        mr = np.asarray(mr, dtype=float) if _is_array(mr) else float(mr)
        sqrt = np.sqrt if _is_array(mr) else math.sqrt
        stiff = {"kp": self.kp, "kc": self.kc}
        if self.adhesion != "none":
            stiff["kca"] = self.kca
        name = max(stiff, key=stiff.get)      # ties: kp, then kc
        out = {f"normal contact, stiffest branch {name} = {stiff[name]:g}":
               math.pi * sqrt(mr / stiff[name])}
        if self.damping > 0.0:
            out[f"normal damping gamma_n = {self.damping:g}"] = math.pi * mr / self.damping
        m_t = mr / 3.5
        if self.kt is not None:
            out[f"tangential spring kt = {self.kt:g}"] = math.pi * sqrt(m_t / self.kt)
            if self.gamma_t > 0.0:
                out[f"tangential damping gamma_t = {self.gamma_t:g}"] = math.pi * m_t / self.gamma_t
        m_r = 0.4 * mr
        for what, k, gamma in self._rotational_springs():
            out[f"{what} spring {k:g}"] = math.pi * sqrt(m_r / k)
            if gamma > 0.0:
                out[f"{what} damping {gamma:g}"] = math.pi * m_r / gamma
        return out

    def shortest_time(self, mr):
        """The shortest time scale of a contact of reduced mass ``mr``, time.

        The minimum of :meth:`time_scales`: the time LAMMPS compares the time
        step with (docs/model.md sec. 14.1). It warns above
        ``ADVISED_DT_FRACTION`` (1/20) of it and recommends
        ``RECOMMENDED_DT_FRACTION`` (1/50) of it (:meth:`recommended_dt`).
        """
        times = list(self.time_scales(mr).values())
        return np.minimum.reduce(times) if _is_array(mr) else min(times)

    def recommended_dt(self, mr):
        """A safe, resolved time step for velocity Verlet, time.

        1/50 of :meth:`shortest_time`: the undamped contact time
        ``pi sqrt(mr/k)`` of the stiffest branch (k the largest of kp, kc and,
        with adhesion, kca: the tensile and adhesive ramps are springs too,
        unstable ones), capped by the viscous time ``pi mr / damping`` and,
        with friction, by the tangential times ``pi sqrt(m_t / kt)`` and
        ``pi m_t / gamma_t`` (``m_t = mr/3.5``), as in the LAMMPS time-step
        warning (docs/model.md sec. 14.1).
        """
        return self.shortest_time(mr) * RECOMMENDED_DT_FRACTION

    def stability_limits(self, mr):
        """Largest stable time step of velocity Verlet on each oscillating branch, time.

        A dict ``{what: dt_max}`` (docs/model.md sec. 14.3).  A branch is a
        spring ``k`` with a dashpot ``gamma`` on an effective mass ``m``:
        with ``omega^2 = k/m`` and ``c = gamma/m``, the update of
        ``fix nve/sphere`` (the force sees the half-step velocity) is stable
        for ``omega^2 dt^2 + 2 c dt < 4``, i.e.

            dt < 4 / (c + sqrt(c^2 + 4 omega^2)),

        which is ``2/omega`` undamped and ``2/c`` without a spring.  The
        branches: normal (kp, damping, m = mr; ``k2 <= kp`` and ``k1 <= kp``),
        tangential (kt, gamma_t, ``m_t = mr/3.5``), and rolling and twisting
        (kr, gamma_r and ko, gamma_o, ``m_r = 0.4 mr``).  The tensile and
        adhesive ramps (``-kc``, ``-kca``) have a negative stiffness: they
        grow in the exact solution too, and set no stability limit (they
        enter the advised step of :meth:`time_scales`).

        Parameters
        ----------
        mr : float or ndarray
            Reduced mass, mass.
        """
        _positive("mr", mr)
        mr = np.asarray(mr, dtype=float) if _is_array(mr) else float(mr)
        out = {f"normal contact kp = {self.kp:g}"
               + (f" with damping gamma_n = {self.damping:g}" if self.damping > 0.0 else ""):
               _verlet_limit(self.kp, self.damping, mr)}
        if self.kt is not None:
            out[f"tangential spring kt = {self.kt:g}"
                + (f" with gamma_t = {self.gamma_t:g}" if self.gamma_t > 0.0 else "")
                + " (m_t = mr/3.5)"] = _verlet_limit(self.kt, self.gamma_t, mr / 3.5)
        for what, k, gamma in self._rotational_springs():
            out[f"{what} spring {k:g}" + (f" with damping {gamma:g}" if gamma > 0.0 else "")
                + " (0.4 mr)"] = _verlet_limit(k, gamma, 0.4 * mr)
        return out

    def stable_dt(self, mr):
        """The stability limit of velocity Verlet for the stiffest branch, time.

        The minimum of :meth:`stability_limits`; a time step at or above it
        makes a contact blow up (docs/model.md sec. 14.3).  Undamped and
        frictionless it is ``2 sqrt(mr/kp) = (2/pi) t_c(kp)``.  It is never
        below ``shortest_time(mr) / pi``, i.e. 20/pi = 6.4 times the advised
        step: a limit ``4/(c + sqrt(c^2 + 4 omega^2))`` is at least
        ``1/max(c, omega)``, while the branch's own time scales ``pi/omega``
        and ``pi/c`` are among those of :meth:`time_scales`.
        """
        limits = list(self.stability_limits(mr).values())
        return np.minimum.reduce(limits) if _is_array(mr) else min(limits)

    # ----------------------------------------------------------- LAMMPS text
    def pair_coeff(self):
        """The LAMMPS argument string after ``pair_coeff I J``.

        ``"k1 kp kc phi_f"``, then ``damping g`` if damping > 0, ``unloading
        sqrt`` if sqrt, ``adhesion reversible|jumpin fa kca`` if adhesion is
        on, ``tangential kt mu gamma_t`` if friction is on, then ``rolling
        kr mu_r gamma_r`` and ``twisting ko mu_o gamma_o`` if those are on.
        Numbers use ``repr(float(x))`` so they parse back exactly.
        """
        r = lambda x: repr(float(x))  # noqa: E731
        parts = [r(self.k1), r(self.kp), r(self.kc), r(self.phi_f)]
        if self.damping > 0.0:
            parts += ["damping", r(self.damping)]
        if self.unloading == "sqrt":
            parts += ["unloading", "sqrt"]
        if self.adhesion != "none":
            parts += ["adhesion", self.adhesion, r(self.fa), r(self.kca)]
        if self.kt is not None:
            parts += ["tangential", r(self.kt), r(self.mu), r(self.gamma_t)]
        if self.kr is not None:
            parts += ["rolling", r(self.kr), r(self.mu_r), r(self.gamma_r)]
        if self.ko is not None:
            parts += ["twisting", r(self.ko), r(self.mu_o), r(self.gamma_o)]
        return " ".join(parts)

    # -------------------------------------------------------- transformations
    def tuned(self, phi_f_new):
        """Parameters with a new plasticity depth that keep slow collisions unchanged.

        Appendix B (eq. B.3, docs/model.md sec. 9): with A = (kp - k1)^2 / kp and
        B = phi_f_new / phi_f,
        ``kp' = (2 k1 + A B + sqrt((A B)^2 + 4 k1 A B)) / 2``.
        k1, kc and all modes are kept. For kp == k1 nothing changes but phi_f.
        With ``unloading="sqrt"`` the analogous invariant of eq. 42,
        (kp - k1)^3 / (kp phi_f), is kept instead (see
        :func:`mesocontact.theory.tuned_kp`).
        """
        phi_f_new = _number("phi_f_new", phi_f_new)
        if not (0.0 < phi_f_new <= 1.0):
            raise ValueError(f"phi_f_new ({phi_f_new!r}) must satisfy 0 < phi_f_new <= 1")
        from .theory import tuned_kp  # local import: theory depends only on numpy

        kp_new = float(tuned_kp(self.k1, self.kp, self.phi_f, phi_f_new, self.unloading))
        return replace(self, kp=kp_new, phi_f=phi_f_new)

    def mixed(self, other):
        """I-J parameters mixed from I-I (self) and J-J (other) (docs/model.md sec. 2.2).

        k1, kp, kc, kca and damping by the harmonic mean 2ab/(a+b) (0 if either
        is 0), phi_f by the arithmetic mean, fa by the geometric mean. The
        unloading and adhesion modes must agree. With friction: kt and gamma_t
        harmonic, mu arithmetic; friction must be on for both or for neither.
        Rolling and twisting resistance likewise: kr, gamma_r, ko, gamma_o
        harmonic, mu_r, mu_o arithmetic; each on for both or for neither.

        Raises
        ------
        ValueError
            If the modes differ (the message names both), or the mixed values
            violate a rule (e.g. kc mixes to 0 while kca defaults to kc).
        """
        if not isinstance(other, Params):
            raise ValueError(f"other ({other!r}) must be a Params")
        if self.unloading != other.unloading:
            raise ValueError(
                f"unloading modes differ ({self.unloading!r} vs {other.unloading!r}); "
                "cannot mix, set the I J pair explicitly"
            )
        if self.adhesion != other.adhesion:
            raise ValueError(
                f"adhesion modes differ ({self.adhesion!r} vs {other.adhesion!r}); "
                "cannot mix, set the I J pair explicitly"
            )
        on = self.adhesion != "none"
        friction = {}
        for what, (k, mu, gamma) in (("tangential friction", ("kt", "mu", "gamma_t")),
                                     *_RESISTANCES):
            mine, theirs = (tuple(getattr(p, n) for n in (k, mu, gamma)) for p in (self, other))
            if (mine[0] is None) != (theirs[0] is None):
                raise ValueError(
                    f"{what} is on for one type and off for the other "
                    f"({None if mine[0] is None else mine!r} vs "
                    f"{None if theirs[0] is None else theirs!r}); "
                    "cannot mix, set the I J pair explicitly"
                )
            if mine[0] is not None:
                friction.update({k: _harmonic(mine[0], theirs[0]),
                                 mu: 0.5 * (mine[1] + theirs[1]),
                                 gamma: _harmonic(mine[2], theirs[2])})
        return Params(
            k1=_harmonic(self.k1, other.k1),
            kp=_harmonic(self.kp, other.kp),
            kc=_harmonic(self.kc, other.kc),
            phi_f=0.5 * (self.phi_f + other.phi_f),
            damping=_harmonic(self.damping, other.damping),
            unloading=self.unloading,
            adhesion=self.adhesion,
            fa=math.sqrt(self.fa * other.fa) if on else 0.0,
            kca=_harmonic(self.kca, other.kca) if on else None,
            **friction,
        )


def reduced_radius(a1, a2):
    """Reduced radius a12 = 2 a1 a2 / (a1 + a2) (docs/model.md sec. 1), distance.

    ``a2 = inf`` (a flat wall) gives 2 a1. Broadcasts over numpy arrays.
    """
    _positive("a1", a1, allow_inf=True)
    _positive("a2", a2, allow_inf=True)
    if _is_array(a1, a2):
        a1 = np.asarray(a1, dtype=float)
        a2 = np.asarray(a2, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.where(np.isinf(a2), 2.0 * a1, 2.0 * a1 * a2 / (a1 + a2))
    if math.isinf(a2):
        return 2.0 * a1
    if math.isinf(a1):
        return 2.0 * a2
    return 2.0 * a1 * a2 / (a1 + a2)


def sphere_mass(radius, density):
    """Mass of a sphere (scalars or arrays), as LAMMPS ``set ... density``
    computes it for atom_style sphere."""
    _positive("radius", radius)
    _positive("density", density)
    return 4.0 / 3.0 * math.pi * radius**3 * density


def reduced_mass(m1, m2):
    """Reduced mass mr = m1 m2 / (m1 + m2) (docs/model.md sec. 1), mass.

    ``m2 = inf`` (a frozen partner) gives m1. Broadcasts over numpy arrays.
    """
    _positive("m1", m1, allow_inf=True)
    _positive("m2", m2, allow_inf=True)
    if _is_array(m1, m2):
        m1 = np.asarray(m1, dtype=float)
        m2 = np.asarray(m2, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.where(np.isinf(m2), m1, m1 * m2 / (m1 + m2))
    if math.isinf(m2):
        return float(m1)
    if math.isinf(m1):
        return float(m2)
    return m1 * m2 / (m1 + m2)
