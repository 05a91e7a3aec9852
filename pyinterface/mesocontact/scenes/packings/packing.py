"""A bed poured under gravity, settled and measured: on a rough frozen floor, or in a box.

:func:`pour_input` writes the LAMMPS input of the pour and :func:`pack` runs it
in-process and measures the bed (packing fraction and coordination in a bulk
slab; in the box also the forces on the walls), returning plain numbers and
numpy arrays; :func:`coordination`, :func:`slab_volume_fraction` and
:func:`volume_fraction_profile` are the measurements. Grains, contact, Bond
number, walls and time step: :mod:`mesocontact.scenes.many_grains`. Plots live
in :mod:`mesocontact.plots.packing`, the command line in
:mod:`mesocontact.cli.packing`; the plain-LAMMPS versions of the same scene are
``examples/in.pour`` and ``examples/in.pour_box``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ...engines.threads import thread_count
from .many_grains import (GRAVITY, _atoms, _pairs, _Pour, _settle,
                          _wall_touching)

__all__ = [
    "PackConfig", "PackResult", "pour_input", "pack",
    "slab_volume_fraction", "window_volume_fraction", "volume_fraction_profile", "coordination",
]

#: the box walls: fix IDs, and the support IDs their contacts get in :func:`coordination`
_BOX_WALLS = {"mc_floor": -1, "mc_wx": -2, "mc_wy": -3}


@dataclass(frozen=True)
class PackConfig(_Pour):
    """A bed poured under gravity onto a frozen rough floor (periodic in x, y), or into
    a box with flat walls (``box=True``).

    Pouring (drag, insertion, settling criterion): :class:`_Pour`. Friction
    mu = 0.5 by default (``tangential kt mu gamma_t`` with kt = 2/7 k1,
    gamma_t = 2/7 gamma_n): without it sticky grains slide into dense beds
    (measured: Bo = 5, mu = 0 gives phi = 0.656).

    Additional fields: ``floor_cells`` (the box is ``floor_cells * 2 a0``
    wide; on the rough floor that many floor grains per side), ``box``
    (flat walls instead of the periodic cell: a floor ``zplane 0 NULL`` and
    side walls ``xplane 0 L``, ``yplane 0 L`` of ``fix wall/gran/luding``,
    all with the grains' law, adhesion included; non-periodic),
    ``side_mu`` (friction of the side walls, box only; 0 by default, so they
    carry no weight and the floor carries all of it; the floor has the
    grains' friction mu), ``measure_time`` (box only: the wall forces are
    averaged over this time after the bed has settled, s), ``rolling`` and
    ``twisting`` (the coefficients mu_r and mu_o of rolling and twisting
    resistance, docs/model.md sec. 12; 0, off, by default; they need mu > 0
    and act wherever the law has friction, the floor of the box included).

    Rolling and twisting springs: kr = ko = kt = 2/7 k1 (the tangential
    spring's stiffness) and gamma_r = gamma_o = 2 sqrt(kr m_rot), critical
    damping of two mean grains turning against each other, m_rot = I / (2
    a'^2) = 0.8 m0 (:attr:`resistance_mass`): 0.032 kg/s; damping ratio 0.71
    against an equal frozen floor grain (m_rot = I / a'^2) and 1.4 against a
    flat wall (I / a^2). Its damping time pi 0.4 mr / gamma_r (LAMMPS's bound,
    the lightest pair) is 0.57 t_c(kp), so the time step shrinks by that
    factor (:attr:`dt`). Measured (400 grains, seeds 1-4; README): rolling
    resistance loosens every bed, dry and sticky: at Bo = 10 phi = 0.464 (no
    rolling resistance), 0.440 (mu_r = 0.1), 0.400 (0.3).

    Why a drag: grains dropped from tens of diameters hit the bed at ~1 m/s
    (chi ~ 3), with kinetic energies a thousand times the adhesion energy
    ``fa |delta_a|`` even at Bo = 10, and build a dense bed whatever the
    adhesion (measured, 400 grains: free fall gives phi = 0.606 dry and 0.592
    at Bo = 10). Fine cohesive powders settle through air at their terminal
    speed; v_t = 0.1 m/s (chi = 0.34) lets dry grains still bounce and roll,
    while sticky ones are captured where they first touch (v_f^a =
    fa/sqrt(m kca) = 0.073 m/s at Bo = 10, eq. 20, is above the rebound
    speed after one inelastic bounce).
    """

    floor_cells: int = 6
    box: bool = False
    side_mu: float = 0.0
    measure_time: float = 0.02
    rolling: float = 0.0
    twisting: float = 0.0

    def __post_init__(self):
        for name in ("rolling", "twisting"):   # before the law is built from them
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} ({value!r}) must be a finite number >= 0")
            if value > 0 and not self.mu > 0:
                raise ValueError(f"{name} ({value!r}) resistance acts at contacts held by "
                                 f"the tangential spring: it needs mu > 0 (mu = {self.mu!r})")
        super().__post_init__()
        if not (isinstance(self.floor_cells, (int, np.integer)) and self.floor_cells >= 3):
            raise ValueError(f"floor_cells ({self.floor_cells!r}) must be an integer >= 3")
        if self.box and self.floor_cells < 5:
            raise ValueError(f"floor_cells ({self.floor_cells!r}) must be >= 5 with box=True: "
                             "the bulk window keeps 2 d from each side wall")
        if not (self.side_mu >= 0.0 and math.isfinite(self.side_mu)):
            raise ValueError(f"side_mu ({self.side_mu!r}) must be a finite number >= 0")
        if self.side_mu > 0 and not self.box:
            raise ValueError(f"side_mu ({self.side_mu!r}) is the friction of the box's side "
                             "walls: it needs box=True")
        if not self.measure_time > 0:
            raise ValueError(f"measure_time ({self.measure_time!r}) must be > 0")

    @property
    def width(self) -> float:
        return self.floor_cells * 2.0 * self.radius

    @property
    def floor_params(self):
        """Law of the box floor: the grains' own (adhesion and friction mu)."""
        return self.wall_params(mu=self.mu, sticky=True)

    @property
    def side_params(self):
        """Law of the box's side walls: the grains' own, with friction side_mu."""
        return self.wall_params(mu=self.side_mu, sticky=True)

    @property
    def wall_contacts(self) -> tuple:
        return (self.floor_params, self.side_params) if self.box else ()

    @property
    def settle_rotation(self) -> bool:
        return not (self.box and self.side_mu == 0.0)

    @property
    def _amax(self) -> float:
        return self.radius * (1 + self.polydispersity)

    @property
    def insert_margin(self) -> float:
        """Distance of the column from the side walls (box), m."""
        return 1.05 * self._amax if self.box else 0.0

    @property
    def column_area(self) -> float:
        return (self.width - 2 * self.insert_margin) ** 2

    @property
    def insert_zlo(self) -> float:
        if self.box:   # the floor is the plane z = 0
            return 1.1 * self._amax
        # floor centres jitter in +-a0/2 about z = 0: tops reach 1.5 a0; leave a gap
        return 1.5 * self.radius + 1.1 * self._amax

    @property
    def measure_steps(self) -> int:
        """Steps of the wall-force average (box), a whole number of settling chunks."""
        return self.chunk_steps * max(1, int(round(self.measure_time / self.check_every)))

    # rolling and twisting resistance (docs/model.md sec. 12) ----------------
    @property
    def resistance_mass(self) -> float:
        """m_rot = I / (2 a'^2) = 0.8 m0 (kg): the mass of the rolling (and twisting) mode
        of two mean grains.

        Two equal grains (I = 2/5 m0 a0^2, a' = a0/2) turning against each other,
        w_j = -w_i, do not slip at the contact point, so only the rolling spring
        acts: with xi_r = a' theta (theta the relative angle) each feels the
        torque a'^2 (kr theta + gamma_r theta'), and I theta''/2 = -a'^2 (kr theta
        + gamma_r theta'), a spring-dashpot of mass I / (2 a'^2). Twisting about
        n is the same with n . w."""
        return 0.4 * self.mass * self.radius ** 2 / (2.0 * (0.5 * self.radius) ** 2)

    @property
    def resistance_stiffness(self) -> float | None:
        """kr = ko = kt of the grains' friction (2/7 k1), N/m; None without friction."""
        return super().wall_params(mu=self.mu, sticky=True).kt

    @property
    def resistance_damping(self) -> float | None:
        """gamma_r = gamma_o = 2 sqrt(kr m_rot), kg/s: the rolling and twisting springs
        of two mean grains critically damped; None without friction."""
        k = self.resistance_stiffness
        return None if k is None else 2.0 * math.sqrt(k * self.resistance_mass)

    def wall_params(self, *, mu: float, sticky: bool):
        """The grains' law (:meth:`_Grains.wall_params`) with this bed's rolling and
        twisting resistance where it has friction: ``kr = ko = kt``, ``mu_r =
        rolling``, ``mu_o = twisting``, ``gamma_r = gamma_o`` critical
        (:attr:`resistance_damping`). LAMMPS's time-step check, and with it
        :meth:`Params.recommended_dt` and :attr:`dt`, then also resolve the
        rolling damping time (shorter than t_c(kp) here)."""
        p = super().wall_params(mu=mu, sticky=sticky)
        if p.kt is None or not (self.rolling > 0 or self.twisting > 0):
            return p
        kw, gamma = {}, self.resistance_damping
        if self.rolling > 0:
            kw.update(kr=p.kt, mu_r=float(self.rolling), gamma_r=gamma)
        if self.twisting > 0:
            kw.update(ko=p.kt, mu_o=float(self.twisting), gamma_o=gamma)
        return replace(p, **kw)


def _floor_lines(cfg: PackConfig) -> list[str]:
    """The rough floor: frozen type-2 grains on a jittered square lattice."""
    a0, L = cfg.radius, cfg.width
    return [
        f"lattice sc {2 * a0!r} origin 0.5 0.5 0",
        f"region mc_floor block 0 {L!r} 0 {L!r} {-0.1 * a0!r} {0.1 * a0!r} units box",
        "create_atoms 2 region mc_floor",
        f"variable mc_jitter atom {0.5 * a0!r}*random(-1,1,{cfg.seed + 104729})",
        "set type 2 z v_mc_jitter",
        f"set type 2 diameter {2 * a0!r}",
        f"set type 2 density {cfg.density!r}",
    ]


def _box_wall_lines(cfg: PackConfig) -> list[str]:
    """Floor and side walls (each with its per-atom contacts), their averaged forces."""
    L = cfg.width
    floor, side = cfg.floor_params.pair_coeff(), cfg.side_params.pair_coeff()
    return [
        f"fix mc_floor grains wall/gran/luding {floor} zplane 0.0 NULL contacts",
        f"fix mc_wx grains wall/gran/luding {side} xplane 0.0 {L!r} contacts",
        f"fix mc_wy grains wall/gran/luding {side} yplane 0.0 {L!r} contacts",
        # rows 1-7 of each wall's vector (lo force, hi force, contacts), averaged
        # over the measurement window (a whole number of settling chunks)
        f"fix mc_wavg grains ave/time 1 {cfg.measure_steps} {cfg.measure_steps} "
        "f_mc_floor f_mc_wx f_mc_wy mode vector",
        "variable mc_vcmz equal vcm(grains,z)",
    ]


def pour_input(cfg: PackConfig) -> str:
    """LAMMPS input of the pour, up to (not including) the first ``run``.

    Rough floor (default): ``floor_cells^2`` grains of radius a0 on a square
    lattice of spacing 2 a0 (touching), heights jittered by up to +-a0/2
    (rough), type 2, held by ``fix freeze`` and not integrated; periodic in x
    and y. Box (``box=True``): non-periodic, a flat floor at z = 0 and side
    walls at 0 and L in x and y (``fix wall/gran/luding`` ``mc_floor``,
    ``mc_wx``, ``mc_wy``), their vectors averaged by ``mc_wavg``. Grains: type
    1, created at random without overlap in a column above the floor at volume
    fraction ``insert_fraction``, at rest. Defines ``v_mc_kepg`` (kinetic
    energy per grain / (m0 g d0)) and the contact computes ``mc_pairs``
    (delta dmax) and ``mc_ids`` (the two atom IDs), both with ``cutoff radius``.
    """
    a0 = cfg.radius
    L = cfg.width
    m = cfg.insert_margin
    zlo, zhi = cfg.insert_zlo, cfg.insert_zlo + cfg.insert_height
    top = zhi + 10 * a0
    skin = 0.2 * a0
    lines = cfg._common_lines("f f f" if cfg.box else "p p f") + [
        f"region mc_box block 0 {L!r} 0 {L!r} {-2 * a0!r} {top!r} units box",
        f"create_box {1 if cfg.box else 2} mc_box",
        *([] if cfg.box else _floor_lines(cfg)),
        f"region mc_column block {m!r} {L - m!r} {m!r} {L - m!r} {zlo!r} {zhi!r} units box",
        *cfg._grain_lines("mc_column", 2.0 * cfg._amax),
        "group grains type 1",
        *cfg._pair_lines(),
        f"neighbor {skin!r} bin",
    ]
    if cfg.box:
        lines += ["neigh_modify every 1 delay 0 check yes", *_box_wall_lines(cfg)]
    else:
        lines += ["group floor type 2",
                  "neigh_modify every 1 delay 0 check yes exclude group floor floor",
                  "fix mc_hold floor freeze"]
    lines += [
        *cfg._motion_lines(),
        "compute mc_pairs all pair/local p1 p2 cutoff radius",
        "compute mc_ids all property/local patom1 patom2 cutoff radius",
        "thermo_style custom step atoms c_mc_ke c_mc_erot v_mc_kepg",
        "thermo_modify lost error norm no",
    ]
    return "\n".join(lines) + "\n"


@dataclass
class BoxWalls:
    """Forces the grains exert on the box walls (N), averaged over ``window`` s at rest.

    ``floor`` is the floor's (fx, fy, fz): fz = -weight when the floor carries
    the bed; ``sides`` the four side walls' (x lo, x hi, y lo, y hi) force
    vectors; ``inertia`` = M (v_cm,z(end) - v_cm,z(start)) / window, the one
    term the balance floor + sides + weight = -inertia leaves (momentum).
    """

    floor: np.ndarray
    sides: np.ndarray              # (4, 3)
    weight: float                  # M g, N
    inertia: float                 # N
    window: float                  # s
    floor_contacts: float          # mean number of grains touching the floor
    ke_start: float                # KE per grain / (m0 g d0) at the window's ends
    ke_end: float

    @property
    def floor_ratio(self) -> float:
        """-F_floor,z / (M g): 1 when the floor carries the whole weight."""
        return float(-self.floor[2] / self.weight)

    @property
    def side_z(self) -> float:
        """Vertical force on the side walls (their friction), N."""
        return float(self.sides[:, 2].sum())

    def summary(self) -> dict:
        return dict(floor_force=self.floor.tolist(), side_forces=self.sides.tolist(),
                    weight=self.weight, floor_ratio=self.floor_ratio, side_z=self.side_z,
                    inertia=self.inertia, window=self.window,
                    floor_contacts=self.floor_contacts, ke_start=self.ke_start,
                    ke_end=self.ke_end)


@dataclass
class PackResult:
    """What :func:`pack` measured. Lengths in m; ``*_d`` in mean diameters 2 a0."""

    config: PackConfig
    packing_fraction: float        # in the slab (box: and 2 d from the side walls)
    coordination: float            # contacts per grain in the slab, rattlers excluded
    coordination_all: float        # contacts per grain in the slab, rattlers included
    rattler_fraction: float        # slab grains with fewer than 2 contacts (after culling)
    contact_histogram: list        # slab grains with 0, 1, 2, ... contacts
    n_slab: int
    slab: tuple                    # (zlo, zhi), m
    floor_top: float               # highest point of the floor, m
    surface: float                 # free surface (half-bulk-density height), m
    settled: bool
    ke_ratio: float                # final kinetic energy per grain / (m0 g d0)
    sim_time: float                # simulated time, s
    steps: int
    wall_time: float
    floor_displacement: float      # largest displacement of a floor grain, m (0 in the box)
    threads: int                   # OpenMP threads of the LAMMPS run
    x: np.ndarray = field(repr=False)        # mobile grains, (n, 3)
    r: np.ndarray = field(repr=False)
    contacts: np.ndarray = field(repr=False)  # contacts per mobile grain (walls included)
    rattler: np.ndarray = field(repr=False)
    profile_z: np.ndarray = field(repr=False)
    profile_phi: np.ndarray = field(repr=False)
    window: tuple = (None, None)   # box: lateral bounds of the measurement window, m
    walls: BoxWalls | None = None  # box: the wall forces

    def summary(self) -> dict:
        c = self.config
        d0 = 2 * c.radius
        out = dict(
            command="pack", n=c.n, bond=c.bond, mu=c.mu, seed=c.seed, beta=c.beta,
            fa=c.fa, kca=c.kca, rolling=c.rolling, twisting=c.twisting,
            pair_coeff=c.params.pair_coeff(), dt=c.dt, box=c.box,
            packing_fraction=self.packing_fraction, coordination=self.coordination,
            coordination_all=self.coordination_all, rattler_fraction=self.rattler_fraction,
            contact_histogram=self.contact_histogram,
            n_slab=self.n_slab, slab_d=[(z - self.floor_top) / d0 for z in self.slab],
            bed_height_d=(self.surface - self.floor_top) / d0, settled=self.settled,
            ke_ratio=self.ke_ratio, sim_time=self.sim_time, steps=self.steps,
            floor_displacement=self.floor_displacement, wall_time=self.wall_time,
            threads=self.threads)
        if self.walls is not None:
            out.update(side_mu=c.side_mu, floor_coeff=c.floor_params.pair_coeff(),
                       side_coeff=c.side_params.pair_coeff(),
                       window_d=[w / d0 for w in self.window], walls=self.walls.summary())
        return out


def coordination(pair_ids, grain_ids, support_ids=(), min_contacts=2):
    """Contacts per grain, and rattlers by iterative culling.

    Parameters
    ----------
    pair_ids : (m, 2) int array
        Atom IDs of the pairs in contact.
    grain_ids : int array
        IDs of the mobile grains.
    support_ids : int array
        IDs of fixed grains (the floor): they count as contacts, are never
        rattlers and are not grains.
    min_contacts : int
        A grain with fewer contacts than this (0 or 1 for the default 2)
        cannot be in force balance with non-zero forces (a single contact
        force has no partner to balance it, unless it exactly opposes
        gravity), so it carries no load: a rattler. Removing it can
        leave its partner with too few contacts, so culling repeats until
        no grain is below ``min_contacts``.

    Returns
    -------
    contacts : int array
        Contacts of every grain in ``grain_ids`` (all partners).
    rattler : bool array
    contacts_backbone : int array
        Contacts with non-rattler partners only (0 for rattlers).
    """
    grain_ids = np.asarray(grain_ids)
    index = {int(t): k for k, t in enumerate(grain_ids)}
    support = set(int(t) for t in support_ids)
    ng = grain_ids.size
    nbrs = [[] for _ in range(ng)]   # partner index, -1 for a support
    for i, j in np.asarray(pair_ids, dtype=int).reshape(-1, 2):
        ki, kj = index.get(int(i)), index.get(int(j))
        if ki is not None and kj is not None:
            nbrs[ki].append(kj)
            nbrs[kj].append(ki)
        elif ki is not None and int(j) in support:
            nbrs[ki].append(-1)
        elif kj is not None and int(i) in support:
            nbrs[kj].append(-1)
    contacts = np.array([len(nb) for nb in nbrs], dtype=int)
    rattler = np.zeros(ng, dtype=bool)
    live = contacts.copy()
    while True:
        new = (~rattler) & (live < min_contacts)
        if not new.any():
            break
        rattler |= new
        for k in np.flatnonzero(new):
            for m in nbrs[k]:
                if m >= 0 and not rattler[m]:
                    live[m] -= 1
    backbone = np.where(rattler, 0, live)
    return contacts, rattler, backbone


def slab_volume_fraction(z, r, zlo, zhi, area):
    """Solid volume fraction of spheres (centres z, radii r) in the slab zlo < z < zhi.

    Exact: each sphere contributes the volume of its segment between the
    planes, ``pi [r^2 h - ((z2 - zc)^3 - (z1 - zc)^3) / 3]``. Overlaps are
    counted twice (they are ~0.1 % of a radius deep here: negligible).
    """
    z = np.asarray(z, dtype=float)
    r = np.asarray(r, dtype=float)
    z1 = np.clip(zlo, z - r, z + r)
    z2 = np.clip(zhi, z - r, z + r)
    vol = np.pi * (r ** 2 * (z2 - z1) - ((z2 - z) ** 3 - (z1 - z) ** 3) / 3.0)
    return float(vol.sum() / (area * (zhi - zlo)))


def _chord_integral(rho, lo, hi):
    """int_lo^hi sqrt(rho^2 - x^2) dx, lo and hi clipped to [-rho, rho] (0 if hi <= lo)."""
    lo = np.clip(lo, -rho, rho)
    hi = np.clip(np.maximum(hi, lo), -rho, rho)

    def g(x):
        s = np.sqrt(np.maximum(rho * rho - x * x, 0.0))
        u = np.divide(x, rho, out=np.zeros_like(x), where=rho > 0)
        return 0.5 * (x * s + rho * rho * np.arcsin(np.clip(u, -1.0, 1.0)))
    return g(hi) - g(lo)


def _corner_area(rho, X, Y):
    """Area of the disc x^2 + y^2 < rho^2 with x < X and y < Y (exact).

    Along x the disc's chord is (-s, s), s = sqrt(rho^2 - x^2); y < Y cuts it to
    (-s, min(s, Y)) where |x| < c = sqrt(rho^2 - Y^2) and removes it elsewhere
    for Y < 0."""
    c = np.sqrt(np.maximum(rho * rho - Y * Y, 0.0))
    xc = np.clip(X, -rho, rho)
    hi = np.minimum(xc, c)
    inner = Y * np.maximum(hi + c, 0.0) + _chord_integral(rho, -c, hi)
    outer = 2.0 * (_chord_integral(rho, -rho, np.minimum(xc, -c)) + _chord_integral(rho, c, xc))
    return np.where(Y >= 0.0, inner + outer, inner)


def _rect_disc_area(rho, x1, x2, y1, y2):
    """Area of the disc of radius rho about the origin inside [x1, x2] x [y1, y2]."""
    return (_corner_area(rho, x2, y2) - _corner_area(rho, x1, y2)
            - _corner_area(rho, x2, y1) + _corner_area(rho, x1, y1))


_GAUSS = np.polynomial.legendre.leggauss(8)


def window_volume_fraction(x, r, lo, hi):
    """Solid volume fraction of spheres (centres x (n, 3), radii r) in the box lo < x < hi.

    Exact to round-off: each sphere's volume inside the box is the integral
    over z of the area of its cross-section (a disc of radius
    sqrt(r^2 - (z - z_c)^2)) inside the rectangle, which is exact
    (:func:`_corner_area`); the integrand is smooth between the heights where
    the disc reaches an edge or a corner of the rectangle, so the z range is
    cut there and each piece integrated by 8-point Gauss-Legendre. Overlaps
    are counted twice (negligible here, as in :func:`slab_volume_fraction`).
    """
    x = np.asarray(x, dtype=float).reshape(-1, 3)
    r = np.asarray(r, dtype=float).ravel()
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    d = np.stack([lo[0] - x[:, 0], hi[0] - x[:, 0], lo[1] - x[:, 1], hi[1] - x[:, 1]], axis=1)
    corners = np.sqrt(d[:, [0, 0, 1, 1]] ** 2 + d[:, [2, 3, 2, 3]] ** 2)
    dist = np.concatenate([np.abs(d), corners], axis=1)                 # (n, 8)
    h = np.sqrt(np.maximum(r[:, None] ** 2 - dist ** 2, 0.0))
    za = np.clip(lo[2], x[:, 2] - r, x[:, 2] + r)
    zb = np.clip(hi[2], x[:, 2] - r, x[:, 2] + r)
    cuts = np.concatenate([za[:, None], zb[:, None], x[:, 2:3] - h, x[:, 2:3] + h], axis=1)
    cuts = np.sort(np.clip(cuts, za[:, None], zb[:, None]), axis=1)     # (n, 18)
    a, b = cuts[:, :-1, None], cuts[:, 1:, None]
    nodes, weights = _GAUSS
    z = 0.5 * (a + b) + 0.5 * (b - a) * nodes
    rho = np.sqrt(np.maximum(r[:, None, None] ** 2 - (z - x[:, 2, None, None]) ** 2, 0.0))
    area = _rect_disc_area(rho, d[:, 0, None, None], d[:, 1, None, None],
                           d[:, 2, None, None], d[:, 3, None, None])
    vol = float(np.sum(0.5 * (b - a) * weights * area))
    return vol / float(np.prod(hi - lo))


def volume_fraction_profile(z, r, area, zmin, zmax, dz):
    """Horizontally averaged solid fraction phi(z) (cross-section area / box area)."""
    zs = np.arange(zmin, zmax + 0.5 * dz, dz)
    h = zs[:, None] - np.asarray(z)[None, :]
    a2 = np.asarray(r)[None, :] ** 2 - h ** 2
    return zs, np.pi * np.clip(a2, 0.0, None).sum(axis=1) / area


def pack(cfg: PackConfig | None = None, *, progress=False, log=None, threads=None,
         **overrides) -> PackResult:
    """Pour ``cfg.n`` grains under gravity onto a rough frozen floor (or into a box),
    settle, measure.

    The run advances in chunks of ``check_every`` seconds until the kinetic
    energy per grain is below ``ke_tol m0 g d0`` or ``max_time`` is reached. In
    the box the settled bed then runs ``measure_time`` more (from a whole
    number of ``measure_time`` windows since the start), over which the wall
    forces are averaged.

    Measurements (all on the final state, rattlers excluded where said):

    - ``floor_top``: highest point of the floor grains (0 in the box);
      ``surface``: the height where the smoothed horizontal profile phi(z)
      last exceeds half the bed's median value (the free surface).
    - The slab: from ``floor_top + 2 d0`` to ``surface - 2 d0``. A rough floor
      perturbs the packing over about two layers (the bed's first layer sits in
      the floor's pockets; ordering near walls decays within a few diameters,
      faster at rough walls), and the free surface is a loose, irregular
      layer about 1-2 d0 thick (here the profile falls from bulk to zero over
      about 1.5 d0). The 2 d0 margins keep both out; the slab must be at least
      one diameter thick (the bed needs about 6 d0, i.e. n >= ~250 for the
      default floor of 6 x 6 grains). In the box the slab also keeps 2 d0
      from each side wall (the window ``2 d0 .. L - 2 d0`` in x and y).
    - ``packing_fraction``: exact solid volume in the slab / slab volume
      (:func:`slab_volume_fraction`; in the box :func:`window_volume_fraction`).
    - ``coordination``: contacts (delta > 0) per grain among slab grains
      (centres in the slab), rattlers culled; ``coordination_all`` with them.
      Floor grains and box walls count as contacts, never as rattlers.

    ``threads``: OpenMP threads of the LAMMPS run; default one per 10,000
    grains up to the cores available (:mod:`mesocontact.engines.threads`).
    A seed's bed depends on the thread count at the level of round-off grown
    by the pour, its statistics do not; ``result.threads`` says how many ran.
    """
    from ...engines.lammps import lammps_session  # noqa: PLC0415

    if cfg is None:
        cfg = PackConfig(**overrides)
    elif overrides:
        cfg = replace(cfg, **overrides)
    threads = thread_count(threads, grains=cfg.n + (0 if cfg.box else cfg.floor_cells ** 2))
    t0 = time.perf_counter()
    nfloor = 0 if cfg.box else cfg.floor_cells ** 2
    walls = None
    with lammps_session(log=log, threads=threads) as lmp:
        lmp.commands_string(pour_input(cfg))
        if lmp.get_natoms() != cfg.n + nfloor:
            raise ValueError(f"random insertion created {lmp.get_natoms() - nfloor} of "
                             f"{cfg.n} grains; lower insert_fraction")
        ids, typ, x0, _ = _atoms(lmp)
        floor0 = x0[typ == 2].copy()
        settled, ke, steps = _settle(lmp, cfg, progress)
        if cfg.box:
            walls, ke, more = _measure_walls(lmp, cfg, steps, ke)
            steps += more
        else:
            lmp.command("run 0 post no")
        ids, typ, x, r = _atoms(lmp)
        pair_ids, _ = _pairs(lmp)
        if cfg.box:
            touching = _wall_touching(lmp, _BOX_WALLS)
            extra = [np.column_stack([ids[t], np.full(t.sum(), _BOX_WALLS[f])])
                     for f, t in touching.items()]
            pair_ids = np.concatenate([pair_ids.reshape(-1, 2), *extra]).astype(int)

    floor = typ == 2
    mobile = ~floor
    floor_disp = float(np.max(np.linalg.norm(x[floor] - floor0, axis=1))) if floor.any() else 0.0
    d0 = 2 * cfg.radius
    L = cfg.width
    area = L ** 2
    floor_top = float(np.max(x[floor, 2] + r[floor])) if floor.any() else 0.0
    xm, rm = x[mobile], r[mobile]
    ztop = float(np.max(xm[:, 2] + rm))
    zs, prof = volume_fraction_profile(xm[:, 2], rm, area, float(np.min(xm[:, 2] - rm)), ztop,
                                       0.05 * d0)
    w = max(1, int(round(d0 / (0.05 * d0))))
    smooth = np.convolve(prof, np.ones(w) / w, mode="same")
    inside = (zs > floor_top) & (smooth > 0.05)
    bulk = float(np.median(smooth[inside])) if inside.any() else 0.0
    above = np.flatnonzero(smooth > 0.5 * bulk)
    surface = float(zs[above[-1]]) if above.size else ztop
    zlo, zhi = floor_top + 2 * d0, surface - 2 * d0
    if zhi - zlo < d0:
        raise ValueError(
            f"bed too thin for a bulk slab: {(surface - floor_top) / d0:.2f} d0 high "
            f"(needs > 5 d0); use more grains")
    if cfg.box:
        window = (2 * d0, L - 2 * d0)
        lateral = np.all((xm[:, :2] > window[0]) & (xm[:, :2] < window[1]), axis=1)
        phi = window_volume_fraction(xm, rm, (window[0], window[0], zlo),
                                     (window[1], window[1], zhi))
    else:
        window = (None, None)
        lateral = np.ones(xm.shape[0], dtype=bool)
        phi = slab_volume_fraction(xm[:, 2], rm, zlo, zhi, area)
    supports = np.concatenate([ids[floor], list(_BOX_WALLS.values()) if cfg.box else []])
    contacts, rattler, backbone = coordination(pair_ids, ids[mobile], supports)
    in_slab = (xm[:, 2] > zlo) & (xm[:, 2] < zhi) & lateral
    nonr = in_slab & ~rattler
    return PackResult(
        config=cfg, packing_fraction=phi,
        coordination=float(backbone[nonr].mean()) if nonr.any() else 0.0,
        coordination_all=float(contacts[in_slab].mean()) if in_slab.any() else 0.0,
        rattler_fraction=float(rattler[in_slab].mean()) if in_slab.any() else 0.0,
        contact_histogram=np.bincount(contacts[in_slab]).tolist(),
        n_slab=int(in_slab.sum()), slab=(zlo, zhi), floor_top=floor_top, surface=surface,
        settled=settled, ke_ratio=ke, sim_time=steps * cfg.dt, steps=steps,
        wall_time=time.perf_counter() - t0, floor_displacement=floor_disp, threads=threads,
        x=xm, r=rm, contacts=contacts, rattler=rattler, profile_z=zs, profile_phi=prof,
        window=window, walls=walls)


def _measure_walls(lmp, cfg: PackConfig, steps: int, ke_start: float):
    """Run the settled box to the end of the next ``measure_steps`` window (at least
    one whole window) and read the averaged wall forces; returns (BoxWalls, KE at the
    end, steps run)."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY  # noqa: PLC0415

    n = cfg.measure_steps
    align = (-steps) % n
    if align:
        lmp.command(f"run {align} pre no post no")
        ke_start = float(lmp.extract_variable("mc_kepg"))
    v0 = float(lmp.extract_variable("mc_vcmz"))
    lmp.command(f"run {n} pre no post no")
    v1 = float(lmp.extract_variable("mc_vcmz"))
    ke_end = float(lmp.extract_variable("mc_kepg"))
    # mc_wavg: 7 rows (lo fx fy fz, hi fx fy fz, contacts) x 3 walls (floor, x, y)
    a = np.array([[lmp.extract_fix("mc_wavg", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, i, j)
                   for j in range(3)] for i in range(7)])
    mass = float(np.sum(lmp.numpy.extract_atom("rmass")[:lmp.get_natoms()]))
    window = n * cfg.dt
    walls = BoxWalls(
        floor=a[0:3, 0].copy(),
        sides=np.array([a[0:3, 1], a[3:6, 1], a[0:3, 2], a[3:6, 2]]),
        weight=mass * GRAVITY, inertia=mass * (v1 - v0) / window, window=window,
        floor_contacts=float(a[6, 0]), ke_start=ke_start, ke_end=ke_end)
    return walls, ke_end, align + n
