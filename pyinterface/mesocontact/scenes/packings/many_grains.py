"""What the many-grain scenes share: grains and contact, LAMMPS lines, reading LAMMPS back.

The scenes (:mod:`~mesocontact.scenes.packing`, :mod:`~mesocontact.scenes.compaction`,
:mod:`~mesocontact.scenes.die`) each write the LAMMPS input text for exactly what
they need and run it in-process (:func:`~mesocontact.engines.lammps.lammps_session`,
which hands LAMMPS's warnings on as Python warnings); their configurations derive
from :class:`_Grains`, those that pour grains under gravity from :class:`_Pour`.

Units and grains
----------------
SI, with the paper's reference grains and contact (docs/model.md sec. 9): mean
radius a0 = 1.1 mm, density 2000 kg/m^3, k1 = 100 N/m, kp = 500 N/m,
phi_f = 0.05 (eta = 4). Radii are uniform in a0 (1 +- 0.1) (mild
polydispersity, enough to prevent crystallisation). Under gravity the
stiffness is high enough: k1 d0 / (m0 g) = 2000, so a grain under ten
layers deforms by about 0.5 % of its radius.

Bond number
-----------
``Bo = fa / (m0 g)`` with m0 the mass of a grain of the mean radius and
g = 9.81 m/s^2 (also in the compaction, which has no gravity: there Bo
is just fa in units of that weight). Adhesion is ``reversible`` with
``kca = fa / (0.05 a0)``: the non-contact range ``|delta_a| = fa/kca``
is 5 % of the radius, short compared with the grain but long compared
with the overlaps under gravity (about 0.5 % of a0), so it does not change
the geometry of the packing, only which pairs hold together. The contact
(plastic) adhesion kc = beta k1 is separate: ``beta = 0`` by default in
the pour (Bo then alone sets the adhesion, and Bo = 0 is a truly dry,
non-sticky bed) and ``beta = 1`` (the paper's value) in the compaction.

Walls
-----
Scenes with walls (``fix wall/gran/luding``, docs/model.md sec. 11) give the
walls the grains' law (:meth:`_Grains.wall_params`), with or without its
adhesion and friction; a wall contact has mr = m_i and a12 = 2 a_i.

Time step
---------
``dt = t_c / steps_per_tc`` with t_c the shortest contact time of the
scene (stiffest branch kp, lightest pair of grains, tangential spring and
damping included: :meth:`Params.recommended_dt` gives t_c/50, the
LAMMPS warning fires above t_c/20); with walls, the shortest grain-wall
contact time (mr = m of the lightest grain) enters the minimum too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...params import REFERENCE_DENSITY, REFERENCE_RADIUS, Params

__all__ = ["GRAVITY"]

#: Gravitational acceleration of the pour and of the Bond number, m/s^2.
GRAVITY = 9.81


def _sphere_volume(r):
    return 4.0 / 3.0 * math.pi * np.asarray(r, dtype=float) ** 3


@dataclass(frozen=True)
class _Grains:
    """Grain and contact parameters shared by both scenes (SI)."""

    n: int = 400
    bond: float = 0.0                 # Bo = fa / (m0 g)
    seed: int = 1
    radius: float = REFERENCE_RADIUS  # mean radius a0, m
    density: float = REFERENCE_DENSITY
    polydispersity: float = 0.1       # radii uniform in a0 (1 +- polydispersity)
    k1: float = 100.0
    kp: float = 500.0
    beta: float = 0.0                 # kc = beta k1
    phi_f: float = 0.05
    damping: float = 0.01             # gamma_n, kg/s: e ~ 0.5 on k1 for two mean grains
    mu: float = 0.0                   # Coulomb friction; 0 = frictionless (no tangential)
    adhesion_range: float = 0.05      # fa / kca in units of a0
    steps_per_tc: float = 50.0

    def __post_init__(self):
        if not (isinstance(self.n, (int, np.integer)) and self.n >= 2):
            raise ValueError(f"n ({self.n!r}) must be an integer >= 2")
        if not (self.bond >= 0.0 and math.isfinite(self.bond)):
            raise ValueError(f"bond ({self.bond!r}) must be a finite number >= 0")
        if not (self.mu >= 0.0 and math.isfinite(self.mu)):
            raise ValueError(f"mu ({self.mu!r}) must be a finite number >= 0")
        if not (0.0 <= self.polydispersity < 0.5):
            raise ValueError(f"polydispersity ({self.polydispersity!r}) must be in [0, 0.5)")
        if not self.adhesion_range > 0.0:
            raise ValueError(f"adhesion_range ({self.adhesion_range!r}) must be > 0")
        if not self.steps_per_tc >= 20.0:
            raise ValueError(f"steps_per_tc ({self.steps_per_tc!r}) must be >= 20 "
                             "(LAMMPS warns above dt = t_c/20)")
        if not (isinstance(self.seed, (int, np.integer)) and self.seed >= 1):
            raise ValueError(f"seed ({self.seed!r}) must be an integer >= 1")
        self.params  # validates the contact parameters  # noqa: B018

    # derived -----------------------------------------------------------
    @property
    def mass(self) -> float:
        """m0: mass of a grain of the mean radius, kg."""
        return float(_sphere_volume(self.radius) * self.density)

    @property
    def fa(self) -> float:
        """Non-contact adhesion force fa = Bo m0 g, N."""
        return self.bond * self.mass * GRAVITY

    @property
    def kca(self) -> float | None:
        """Non-contact adhesion stiffness, N/m: the range fa/kca is adhesion_range * a0."""
        return self.fa / (self.adhesion_range * self.radius) if self.bond > 0 else None

    @property
    def params(self) -> Params:
        """The pair coefficients (same for every type pair)."""
        return self.wall_params(mu=self.mu, sticky=True)

    def wall_params(self, *, mu: float, sticky: bool) -> Params:
        """The grains' law for a wall (or for the grains: ``mu=self.mu, sticky=True``).

        ``sticky=False`` drops the adhesion (kc = 0, no fa): a wall the grains
        do not stick to. ``mu > 0`` adds friction ``tangential kt mu gamma_t``
        with kt = 2/7 k1 and gamma_t = 2/7 gamma_n: the tangential oscillation
        of a rolling sphere (effective mass 2/7 mr) then has the period and
        the damping ratio of the normal one on k1.
        """
        kw = dict(k1=self.k1, kp=self.kp, kc=self.beta * self.k1 if sticky else 0.0,
                  phi_f=self.phi_f, damping=self.damping)
        if sticky and self.bond > 0:
            kw.update(adhesion="reversible", fa=self.fa, kca=self.kca)
        if mu > 0:
            kw.update(kt=2.0 / 7.0 * self.k1, mu=mu, gamma_t=2.0 / 7.0 * self.damping)
        return Params(**kw)

    @property
    def wall_contacts(self) -> tuple:
        """The Params of every wall of the scene (none here; scenes with walls override)."""
        return ()

    @property
    def solid_volume(self) -> float:
        """Expected total grain volume, m^3 (<(1 + u)^3> = 1 + p^2 for u uniform in [-p, p])."""
        return self.n * float(_sphere_volume(self.radius)) * (1 + self.polydispersity ** 2)

    @property
    def lightest_mass(self) -> float:
        """Mass of the smallest grain, kg: mr of its wall contacts."""
        return float(_sphere_volume(self.radius * (1 - self.polydispersity))) * self.density

    @property
    def lightest_pair_mass(self) -> float:
        """Reduced mass of two of the smallest grains, kg."""
        return 0.5 * self.lightest_mass

    @property
    def dt(self) -> float:
        """t_c / steps_per_tc, s: t_c of the stiffest branch of the lightest pair, or of
        the lightest grain on a wall (mr = m) if that is shorter."""
        dts = [self.params.recommended_dt(self.lightest_pair_mass)]
        dts += [w.recommended_dt(self.lightest_mass) for w in self.wall_contacts]
        return min(dts) * 50.0 / self.steps_per_tc

    def _common_lines(self, boundary: str) -> list[str]:
        return [
            "units si",
            "atom_style sphere",
            "atom_modify map array",
            f"boundary {boundary}",
            "newton off",
            "comm_modify vel yes",
        ]

    def _grain_lines(self, region: str, overlap: float) -> list[str]:
        """Create type-1 grains at random in ``region`` and give them radii and mass."""
        a0, p = self.radius, self.polydispersity
        return [
            f"create_atoms 1 random {self.n} {self.seed} {region} "
            f"overlap {overlap!r} maxtry 1000 units box",
            f"variable mc_diam atom {2 * a0!r}*(1-{p!r}+{2 * p!r}*random(0,1,{self.seed + 7919}))",
            "set type 1 diameter v_mc_diam",
            f"set type 1 density {self.density!r}",
        ]

    def _pair_lines(self) -> list[str]:
        return ["pair_style gran/luding", f"pair_coeff * * {self.params.pair_coeff()}"]


@dataclass(frozen=True)
class _Pour(_Grains):
    """Grains poured under gravity, through a drag, from a random gas at rest, and settled.

    Friction mu = 0.5 by default (without it sticky grains slide into dense beds).
    Fields: ``insert_fraction`` (volume fraction of the random gas the grains
    start from, at rest), ``drag_speed`` (terminal speed v_t of a drag
    ``fix viscous`` with gamma = m0 g / v_t, m/s; None for free fall),
    ``ke_tol`` (settled when the kinetic energy per grain, translational plus
    rotational (see :attr:`settle_rotation`), is below ``ke_tol * m0 g 2 a0``), ``max_time`` (time cap of the
    settling, s; None: the larger of 1 s and three times the time the column
    takes to land), ``check_every`` (s between checks). A scene gives the
    horizontal area of its column (``column_area``) and its bottom
    (``insert_zlo``).
    """

    mu: float = 0.5
    insert_fraction: float = 0.2
    drag_speed: float | None = 0.1
    ke_tol: float = 1e-5
    max_time: float | None = None
    check_every: float = 0.005

    def __post_init__(self):
        super().__post_init__()
        if not (0.0 < self.insert_fraction <= 0.25):
            raise ValueError(f"insert_fraction ({self.insert_fraction!r}) must be in (0, 0.25] "
                             "(random insertion fails near 0.3)")
        if not (self.ke_tol > 0 and self.check_every > 0):
            raise ValueError("ke_tol and check_every must be > 0")
        if self.max_time is not None and not self.max_time > 0:
            raise ValueError(f"max_time ({self.max_time!r}) must be > 0, or None (automatic)")
        if self.drag_speed is not None and not self.drag_speed > 0:
            raise ValueError(f"drag_speed ({self.drag_speed!r}) must be > 0, or None for no drag")

    @property
    def drag(self) -> float | None:
        """Drag coefficient m0 g / v_t of fix viscous (kg/s), None without drag."""
        return None if self.drag_speed is None else self.mass * GRAVITY / self.drag_speed

    @property
    def column_area(self) -> float:  # pragma: no cover - every scene overrides it
        raise NotImplementedError

    @property
    def insert_zlo(self) -> float:  # pragma: no cover - every scene overrides it
        raise NotImplementedError

    @property
    def insert_height(self) -> float:
        return self.solid_volume / (self.insert_fraction * self.column_area)

    @property
    def fall_time(self) -> float:
        """Time for the top of the column to reach the floor (free fall or at v_t), s."""
        h = self.insert_height + self.insert_zlo
        t = math.sqrt(2 * h / GRAVITY)
        return t if self.drag_speed is None else max(t, 0.5 * h / self.drag_speed)

    @property
    def time_cap(self) -> float:
        """max_time, or the larger of 1 s and three landing times, s."""
        return self.max_time if self.max_time is not None else max(1.0, 3.0 * self.fall_time)

    @property
    def weight_energy(self) -> float:
        """m0 g d0, J: the energy scale of the settling criterion."""
        return self.mass * GRAVITY * 2.0 * self.radius

    @property
    def chunk_steps(self) -> int:
        """Steps between settling checks (``check_every / dt``)."""
        return max(1, int(round(self.check_every / self.dt)))

    @property
    def settle_rotation(self) -> bool:
        """Whether the settling criterion counts rotational kinetic energy.

        True, unless the scene has frictionless walls: a grain pressed by one
        grain against frictionless walls can spin for ever about that contact's
        normal (nothing resists it without twisting resistance, docs/model.md
        sec. 12, which the scenes leave off by default), so there only
        translations count."""
        return True

    def _motion_lines(self) -> list[str]:
        """Gravity, drag, integration and time step of group ``grains``; ``v_mc_kepg``
        (kinetic energy per grain / (m0 g d0), rotations included if
        :attr:`settle_rotation`)."""
        ke = "(c_mc_ke+c_mc_erot)" if self.settle_rotation else "c_mc_ke"
        return [
            f"fix mc_gravity grains gravity {GRAVITY!r} vector 0 0 -1",
            *([f"fix mc_drag grains viscous {self.drag!r}"] if self.drag is not None else []),
            "fix mc_nve grains nve/sphere",
            f"timestep {self.dt!r}",
            "compute mc_ke grains ke",
            "compute mc_erot grains erotate/sphere",
            f"variable mc_kepg equal {ke}/{self.n}/{self.weight_energy!r}",
        ]


def _settle(lmp, cfg: _Pour, progress, *, min_time=None, max_time=None, desc="settling"):
    """Run chunks of ``check_every`` until settled or ``max_time`` (default
    ``time_cap``); returns (settled, kinetic energy per grain / (m0 g d0), steps run).

    The first chunk is a full ``run`` (setup), the rest ``pre no``. A grain at
    rest at t = 0 has no kinetic energy: the bed counts as settled only after
    ``min_time`` (default: the column has had time to land, ``fall_time``).
    """
    min_time = cfg.fall_time if min_time is None else min_time
    max_time = cfg.time_cap if max_time is None else max_time
    chunk = cfg.chunk_steps
    nchunks = max(1, int(math.ceil(max_time / (chunk * cfg.dt))))
    lmp.command(f"thermo {chunk}")
    bar = _progress(nchunks, desc, progress, "chunk")
    ke, steps = math.inf, 0
    try:
        for k in range(nchunks):
            lmp.command(f"run {chunk} pre {'yes' if k == 0 else 'no'} post no")
            steps += chunk
            ke = float(lmp.extract_variable("mc_kepg"))
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"KE/(N m g d) = {ke:.2e}")
            if steps * cfg.dt >= min_time and ke < cfg.ke_tol:
                return True, ke, steps
    finally:
        if bar is not None:
            bar.close()
    return False, ke, steps


def _atoms(lmp):
    """id-sorted (type, x, radius) of all atoms (serial)."""
    n = lmp.get_natoms()
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    order = np.argsort(ids)
    typ = np.array(lmp.numpy.extract_atom("type")[:n])[order]
    x = np.array(lmp.numpy.extract_atom("x")[:n])[order]
    r = np.array(lmp.numpy.extract_atom("radius")[:n])[order]
    return ids[order], typ, x, r


def _pairs(lmp, ncols=2):
    """Contacts (delta > 0) from the local computes ``mc_pairs`` (``ncols`` columns,
    delta first: ``p1 p2`` = delta dmax, ``p1 p2 p3`` adds k2) and ``mc_ids``
    (patom1 patom2): (ids (m, 2), values (m, ncols))."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY  # noqa: PLC0415

    vals = lmp.numpy.extract_compute("mc_pairs", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    ids = lmp.numpy.extract_compute("mc_ids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    if vals is None or ids is None or len(np.shape(vals)) < 2:
        return np.zeros((0, 2), int), np.zeros((0, ncols))
    vals = np.array(vals, dtype=float).reshape(-1, ncols)
    ids = np.array(ids, dtype=float).reshape(-1, 2).astype(int)
    if vals.shape[0] != ids.shape[0]:
        raise RuntimeError(f"compute pair/local ({vals.shape[0]} rows) and property/local "
                           f"({ids.shape[0]} rows) disagree")
    keep = vals[:, 0] > 0.0
    return ids[keep], vals[keep]


def _wall_touching(lmp, fix_ids):
    """For each wall fix (defined with ``contacts``), the id-sorted flags of the grains
    touching it (delta > 0 in column 1 of the per-atom array): ``{fix_id: bool array}``."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY  # noqa: PLC0415

    n = lmp.get_natoms()
    order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
    out = {}
    for fid in fix_ids:
        arr = np.array(lmp.numpy.extract_fix(fid, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n])
        out[fid] = arr[order, 0] > 0.0
    return out


def _progress(total, desc, progress, unit):
    if not progress:
        return None
    from tqdm import tqdm  # noqa: PLC0415

    return tqdm(total=total, desc=desc, leave=False, unit=unit)
