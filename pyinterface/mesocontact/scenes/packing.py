"""Many-grain scenes with ``pair_style gran/luding``: a poured bed and a compaction.

Each scene is a function that writes the LAMMPS input text for exactly what the
scene needs (:func:`pour_input`, :func:`compact_input`) and a function that
runs it in-process and measures it (:func:`pack`, :func:`compact`), returning
plain numbers and numpy arrays. Plots live in :mod:`mesocontact.plots.packing`,
the command line in :mod:`mesocontact.cli.packing`; the plain-LAMMPS versions of
the same scenes are ``examples/in.pour`` and ``examples/in.compact``.

Units and grains
----------------
SI, with the paper's reference grains and contact (model.md sec. 9): mean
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

Time step
---------
``dt = t_c / steps_per_tc`` with t_c the shortest contact time of the
scene (stiffest branch kp, lightest pair of grains, tangential spring and
damping included: :meth:`Params.recommended_dt` gives t_c/50, the
LAMMPS warning fires above t_c/20).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..params import REFERENCE_DENSITY, REFERENCE_RADIUS, Params

__all__ = [
    "GRAVITY", "PackConfig", "PackResult", "CompactConfig", "CompactResult",
    "pour_input", "compact_input", "pack", "compact",
    "slab_volume_fraction", "volume_fraction_profile", "coordination",
]

#: Gravitational acceleration of the pour and of the Bond number, m/s^2.
GRAVITY = 9.81


def _sphere_volume(r):
    return 4.0 / 3.0 * math.pi * np.asarray(r, dtype=float) ** 3


# ------------------------------------------------------------ configurations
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
        kw = dict(k1=self.k1, kp=self.kp, kc=self.beta * self.k1, phi_f=self.phi_f,
                  damping=self.damping)
        if self.bond > 0:
            kw.update(adhesion="reversible", fa=self.fa, kca=self.kca)
        if self.mu > 0:
            # kt = 2/7 k1 and gamma_t = 2/7 gamma_n: the tangential oscillation of a
            # rolling sphere (effective mass 2/7 mr) then has the period and the
            # damping ratio of the normal one on k1
            kw.update(kt=2.0 / 7.0 * self.k1, mu=self.mu, gamma_t=2.0 / 7.0 * self.damping)
        return Params(**kw)

    @property
    def lightest_pair_mass(self) -> float:
        """Reduced mass of two of the smallest grains, kg."""
        return 0.5 * float(_sphere_volume(self.radius * (1 - self.polydispersity))) * self.density

    @property
    def dt(self) -> float:
        """t_c / steps_per_tc, t_c from the stiffest branch of the lightest pair, s."""
        return self.params.recommended_dt(self.lightest_pair_mass) * 50.0 / self.steps_per_tc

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


# ------------------------------------------------------------------ pouring
@dataclass(frozen=True)
class PackConfig(_Grains):
    """A bed poured under gravity onto a frozen rough floor (periodic in x, y).

    Friction mu = 0.5 by default (``tangential kt mu gamma_t`` with kt = 2/7 k1,
    gamma_t = 2/7 gamma_n): without it sticky grains slide into dense beds
    (measured: Bo = 5, mu = 0 gives phi = 0.656).

    Additional fields: ``floor_cells`` (floor grains per side; the box is
    ``floor_cells * 2 a0`` wide), ``insert_fraction`` (volume fraction of the
    random gas the grains start from, at rest), ``drag_speed`` (terminal
    speed v_t of a drag ``fix viscous`` with gamma = m0 g / v_t, m/s; None
    for free fall), ``ke_tol`` (settled when the kinetic energy per grain,
    translational plus rotational, is below ``ke_tol * m0 g 2 a0``),
    ``max_time`` (time cap, s; None: the larger of 1 s and three times the
    time the column takes to land), ``check_every`` (s between checks).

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

    mu: float = 0.5
    floor_cells: int = 6
    insert_fraction: float = 0.2
    drag_speed: float | None = 0.1
    ke_tol: float = 1e-5
    max_time: float | None = None
    check_every: float = 0.005

    def __post_init__(self):
        super().__post_init__()
        if not (isinstance(self.floor_cells, (int, np.integer)) and self.floor_cells >= 3):
            raise ValueError(f"floor_cells ({self.floor_cells!r}) must be an integer >= 3")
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
    def width(self) -> float:
        return self.floor_cells * 2.0 * self.radius

    @property
    def insert_zlo(self) -> float:
        # floor centres jitter in +-a0/2 about z = 0: tops reach 1.5 a0; leave a gap
        return 1.5 * self.radius + 1.1 * self.radius * (1 + self.polydispersity)

    @property
    def insert_height(self) -> float:
        # <(1 + u)^3> = 1 + p^2 for u uniform in [-p, p]
        vol = self.n * float(_sphere_volume(self.radius)) * (1 + self.polydispersity ** 2)
        return vol / (self.insert_fraction * self.width ** 2)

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


def pour_input(cfg: PackConfig) -> str:
    """LAMMPS input of the pour, up to (not including) the first ``run``.

    Floor: ``floor_cells^2`` grains of radius a0 on a square lattice of
    spacing 2 a0 (touching), heights jittered by up to +-a0/2 (rough), type 2,
    held by ``fix freeze`` and not integrated. Grains: type 1, created at
    random without overlap in a column above the floor at volume fraction
    ``insert_fraction``, at rest. Defines ``v_mc_kepg`` (kinetic energy per
    grain / (m0 g d0)) and the contact computes ``mc_pairs`` (delta dmax)
    and ``mc_ids`` (the two atom IDs), both with ``cutoff radius``.
    """
    a0 = cfg.radius
    L = cfg.width
    zlo, zhi = cfg.insert_zlo, cfg.insert_zlo + cfg.insert_height
    top = zhi + 10 * a0
    skin = 0.2 * a0
    lines = cfg._common_lines("p p f") + [
        f"region mc_box block 0 {L!r} 0 {L!r} {-2 * a0!r} {top!r} units box",
        "create_box 2 mc_box",
        f"lattice sc {2 * a0!r} origin 0.5 0.5 0",
        f"region mc_floor block 0 {L!r} 0 {L!r} {-0.1 * a0!r} {0.1 * a0!r} units box",
        "create_atoms 2 region mc_floor",
        f"variable mc_jitter atom {0.5 * a0!r}*random(-1,1,{cfg.seed + 104729})",
        "set type 2 z v_mc_jitter",
        f"set type 2 diameter {2 * a0!r}",
        f"set type 2 density {cfg.density!r}",
        f"region mc_column block 0 {L!r} 0 {L!r} {zlo!r} {zhi!r} units box",
        *cfg._grain_lines("mc_column", 2.0 * a0 * (1 + cfg.polydispersity)),
        "group floor type 2",
        "group grains type 1",
        *cfg._pair_lines(),
        f"neighbor {skin!r} bin",
        "neigh_modify every 1 delay 0 check yes exclude group floor floor",
        "fix mc_hold floor freeze",
        f"fix mc_gravity grains gravity {GRAVITY!r} vector 0 0 -1",
        *([f"fix mc_drag grains viscous {cfg.drag!r}"] if cfg.drag is not None else []),
        "fix mc_nve grains nve/sphere",
        f"timestep {cfg.dt!r}",
        "compute mc_ke grains ke",
        "compute mc_erot grains erotate/sphere",
        f"variable mc_kepg equal (c_mc_ke+c_mc_erot)/{cfg.n}/{cfg.weight_energy!r}",
        "compute mc_pairs all pair/local p1 p2 cutoff radius",
        "compute mc_ids all property/local patom1 patom2 cutoff radius",
        "thermo_style custom step atoms c_mc_ke c_mc_erot v_mc_kepg",
        "thermo_modify lost error norm no",
    ]
    return "\n".join(lines) + "\n"


@dataclass
class PackResult:
    """What :func:`pack` measured. Lengths in m; ``*_d`` in mean diameters 2 a0."""

    config: PackConfig
    packing_fraction: float        # in the slab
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
    floor_displacement: float      # largest displacement of a floor grain, m
    x: np.ndarray = field(repr=False)        # mobile grains, (n, 3)
    r: np.ndarray = field(repr=False)
    contacts: np.ndarray = field(repr=False)  # contacts per mobile grain
    rattler: np.ndarray = field(repr=False)
    profile_z: np.ndarray = field(repr=False)
    profile_phi: np.ndarray = field(repr=False)

    def summary(self) -> dict:
        c = self.config
        d0 = 2 * c.radius
        return dict(
            command="pack", n=c.n, bond=c.bond, mu=c.mu, seed=c.seed, beta=c.beta,
            fa=c.fa, kca=c.kca, pair_coeff=c.params.pair_coeff(), dt=c.dt,
            packing_fraction=self.packing_fraction, coordination=self.coordination,
            coordination_all=self.coordination_all, rattler_fraction=self.rattler_fraction,
            contact_histogram=self.contact_histogram,
            n_slab=self.n_slab, slab_d=[(z - self.floor_top) / d0 for z in self.slab],
            bed_height_d=(self.surface - self.floor_top) / d0, settled=self.settled,
            ke_ratio=self.ke_ratio, sim_time=self.sim_time, steps=self.steps,
            floor_displacement=self.floor_displacement, wall_time=self.wall_time)


def _jsonable(x):
    """Lists of floats with nan as None (strict JSON has no NaN)."""
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(x, dtype=float)]


def _atoms(lmp):
    """id-sorted (type, x, radius) of all atoms (serial)."""
    n = lmp.get_natoms()
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    order = np.argsort(ids)
    typ = np.array(lmp.numpy.extract_atom("type")[:n])[order]
    x = np.array(lmp.numpy.extract_atom("x")[:n])[order]
    r = np.array(lmp.numpy.extract_atom("radius")[:n])[order]
    return ids[order], typ, x, r


def _pairs(lmp):
    """Contacts (delta > 0) from the local computes: id1, id2, delta, dmax."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY  # noqa: PLC0415

    vals = lmp.numpy.extract_compute("mc_pairs", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    ids = lmp.numpy.extract_compute("mc_ids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    if vals is None or ids is None or len(np.shape(vals)) < 2:
        return np.zeros((0, 2), int), np.zeros(0), np.zeros(0)
    vals = np.array(vals, dtype=float).reshape(-1, 2)
    ids = np.array(ids, dtype=float).reshape(-1, 2).astype(int)
    if vals.shape[0] != ids.shape[0]:
        raise RuntimeError(f"compute pair/local ({vals.shape[0]} rows) and property/local "
                           f"({ids.shape[0]} rows) disagree")
    keep = vals[:, 0] > 0.0
    return ids[keep], vals[keep, 0], vals[keep, 1]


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


def volume_fraction_profile(z, r, area, zmin, zmax, dz):
    """Horizontally averaged solid fraction phi(z) (cross-section area / box area)."""
    zs = np.arange(zmin, zmax + 0.5 * dz, dz)
    h = zs[:, None] - np.asarray(z)[None, :]
    a2 = np.asarray(r)[None, :] ** 2 - h ** 2
    return zs, np.pi * np.clip(a2, 0.0, None).sum(axis=1) / area


def _progress(total, desc, progress, unit):
    if not progress:
        return None
    from tqdm import tqdm  # noqa: PLC0415

    return tqdm(total=total, desc=desc, leave=False, unit=unit)


def pack(cfg: PackConfig | None = None, *, progress=False, log=None, **overrides) -> PackResult:
    """Pour ``cfg.n`` grains under gravity onto a rough frozen floor, settle, measure.

    The run advances in chunks of ``check_every`` seconds until the kinetic
    energy per grain is below ``ke_tol m0 g d0`` or ``max_time`` is reached.

    Measurements (all on the final state, rattlers excluded where said):

    - ``floor_top``: highest point of the floor grains; ``surface``: the
      height where the smoothed horizontal profile phi(z) last exceeds half
      the bed's median value (the free surface).
    - The slab: from ``floor_top + 2 d0`` to ``surface - 2 d0``. A rough floor
      perturbs the packing over about two layers (the bed's first layer sits in
      the floor's pockets; ordering near walls decays within a few diameters,
      faster at rough walls), and the free surface is a loose, irregular
      layer about 1-2 d0 thick (here the profile falls from bulk to zero over
      about 1.5 d0). The 2 d0 margins keep both out; the slab must be at least
      one diameter thick (the bed needs about 6 d0, i.e. n >= ~250 for the
      default floor of 6 x 6 grains).
    - ``packing_fraction``: exact solid volume in the slab / slab volume.
    - ``coordination``: contacts (delta > 0) per grain among slab grains
      (centres in the slab), rattlers culled; ``coordination_all`` with them.
    """
    from ..engines.lammps import open_lammps  # noqa: PLC0415

    if cfg is None:
        cfg = PackConfig(**overrides)
    elif overrides:
        cfg = replace(cfg, **overrides)
    t0 = time.perf_counter()
    lmp = open_lammps(log=log)
    try:
        lmp.commands_string(pour_input(cfg))
        if lmp.get_natoms() != cfg.n + cfg.floor_cells ** 2:
            raise ValueError(
                f"random insertion created {lmp.get_natoms() - cfg.floor_cells ** 2} of "
                f"{cfg.n} grains; lower insert_fraction")
        ids, typ, x0, _ = _atoms(lmp)
        floor0 = x0[typ == 2].copy()
        chunk = max(1, int(round(cfg.check_every / cfg.dt)))
        nchunks = max(1, int(math.ceil(cfg.time_cap / (chunk * cfg.dt))))
        lmp.command(f"thermo {chunk}")
        bar = _progress(nchunks, "settling", progress, "chunk")
        settled = False
        ke = math.inf
        steps = 0
        try:
            for k in range(nchunks):
                lmp.command(f"run {chunk} pre {'yes' if k == 0 else 'no'} post no")
                steps += chunk
                ke = float(lmp.extract_variable("mc_kepg"))
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"KE/(N m g d) = {ke:.2e}")
                # a grain at rest at t = 0 has no kinetic energy: wait until the
                # bed has formed (at least the free-fall time of the column)
                fell = steps * cfg.dt > cfg.fall_time
                if fell and ke < cfg.ke_tol:
                    settled = True
                    break
        finally:
            if bar is not None:
                bar.close()
        lmp.command("run 0 post no")
        ids, typ, x, r = _atoms(lmp)
        pair_ids, _, _ = _pairs(lmp)
    finally:
        lmp.close()

    floor = typ == 2
    mobile = ~floor
    floor_disp = float(np.max(np.linalg.norm(x[floor] - floor0, axis=1))) if floor.any() else 0.0
    d0 = 2 * cfg.radius
    area = cfg.width ** 2
    floor_top = float(np.max(x[floor, 2] + r[floor]))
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
    phi = slab_volume_fraction(xm[:, 2], rm, zlo, zhi, area)
    contacts, rattler, backbone = coordination(pair_ids, ids[mobile], ids[floor])
    in_slab = (xm[:, 2] > zlo) & (xm[:, 2] < zhi)
    nonr = in_slab & ~rattler
    return PackResult(
        config=cfg, packing_fraction=phi,
        coordination=float(backbone[nonr].mean()) if nonr.any() else 0.0,
        coordination_all=float(contacts[in_slab].mean()),
        rattler_fraction=float(rattler[in_slab].mean()),
        contact_histogram=np.bincount(contacts[in_slab]).tolist(),
        n_slab=int(in_slab.sum()), slab=(zlo, zhi), floor_top=floor_top, surface=surface,
        settled=settled, ke_ratio=ke, sim_time=steps * cfg.dt, steps=steps,
        wall_time=time.perf_counter() - t0, floor_displacement=floor_disp,
        x=xm, r=rm, contacts=contacts, rattler=rattler, profile_z=zs, profile_phi=prof)


# ---------------------------------------------------------------- compaction
@dataclass(frozen=True)
class CompactConfig(_Grains):
    """Isotropic compaction of a sticky packing in a periodic box (no gravity, no walls).

    The box shrinks affinely (``fix deform ... remap x``) in volume steps from
    ``phi_start`` to ``phi_max`` and back, ``dphi`` apart; each step deforms
    for ``deform_time`` and then relaxes at constant volume for
    ``relax_time`` (s), and the pressure is the virial pressure averaged over
    the second half of the relaxation. Frictionless by default (``mu = 0``):
    the irreversibility comes from the normal contact law alone.
    """

    beta: float = 1.0
    bond: float = 10.0
    phi_gas: float = 0.2          # random gas the grains start from
    phi_start: float = 0.50
    phi_max: float = 0.80
    dphi: float = 0.01
    deform_time: float = 2e-3
    relax_time: float = 6e-3

    def __post_init__(self):
        super().__post_init__()
        if not (0 < self.phi_gas <= 0.25 and self.phi_gas < self.phi_start < self.phi_max < 0.95):
            raise ValueError("need 0 < phi_gas <= 0.25 and phi_gas < phi_start < phi_max < 0.95")
        if not (0 < self.dphi < self.phi_max - self.phi_start):
            raise ValueError(f"dphi ({self.dphi!r}) must be in (0, phi_max - phi_start)")
        if not (self.deform_time > 0 and self.relax_time > 0):
            raise ValueError("deform_time and relax_time must be > 0")

    @property
    def solid_volume(self) -> float:
        """Expected total grain volume (radii uniform in a0 (1 +- p)), m^3."""
        p = self.polydispersity
        return self.n * float(_sphere_volume(self.radius)) * (1 + p ** 2)

    def box_length(self, phi) -> float:
        return (self.solid_volume / phi) ** (1.0 / 3.0)

    def schedule(self):
        """Target volume fractions: loading then unloading (phi_max once)."""
        k = int(math.floor((self.phi_max - self.phi_start) / self.dphi + 1e-9))
        up = self.phi_start + self.dphi * np.arange(k + 1)
        if up[-1] < self.phi_max - 1e-12:
            up = np.append(up, self.phi_max)
        return up, up[-2::-1]


def compact_input(cfg: CompactConfig) -> str:
    """LAMMPS input of the compaction up to the first ``run``: gas, contact, computes.

    Defines ``mc_press`` (virial pressure, Pa), ``mc_pairs`` (delta dmax) and
    ``mc_ids`` (patom1 patom2) with ``cutoff radius``.
    """
    a0 = cfg.radius
    L = cfg.box_length(cfg.phi_gas)
    lines = cfg._common_lines("p p p") + [
        f"region mc_box block 0 {L!r} 0 {L!r} 0 {L!r} units box",
        "create_box 1 mc_box",
        *cfg._grain_lines("NULL", 2.0 * a0 * (1 + cfg.polydispersity)),
        *cfg._pair_lines(),
        f"neighbor {0.2 * a0!r} bin",
        "neigh_modify every 1 delay 0 check yes",
        "fix mc_nve all nve/sphere",
        f"timestep {cfg.dt!r}",
        "compute mc_press all pressure NULL virial",
        "compute mc_pairs all pair/local p1 p2 cutoff radius",
        "compute mc_ids all property/local patom1 patom2 cutoff radius",
        "variable mc_vol equal vol",
        "thermo_style custom step atoms ke c_mc_press vol",
        "thermo_modify norm no",
    ]
    return "\n".join(lines) + "\n"


@dataclass
class CompactResult:
    """Pressure and contact state along a compaction cycle."""

    config: CompactConfig
    phi: np.ndarray               # volume fraction at each volume step
    pressure: np.ndarray          # Pa
    loading: np.ndarray           # True on the loading branch
    limit_fraction: np.ndarray    # contacts with dmax >= delta_p, over all contacts
    coordination: np.ndarray      # contacts per grain
    mean_overlap: np.ndarray      # mean delta / a12 over contacts
    k_eff: np.ndarray             # 3 pi d0 (dP/dphi) / Z, N/m (nan where undefined)
    phi_onset: float              # loading: pressure rises through p_tol (for good)
    phi_residual: float           # unloading: pressure falls through p_tol
    phi_zero: float               # unloading: pressure falls through 0 (then tension)
    p_tol: float
    wall_time: float
    steps: int

    def summary(self) -> dict:
        c = self.config
        load = self.loading
        return dict(
            command="compact", n=c.n, bond=c.bond, beta=c.beta, mu=c.mu, seed=c.seed,
            fa=c.fa, kca=c.kca, pair_coeff=c.params.pair_coeff(), dt=c.dt,
            phi_onset=_jsonable([self.phi_onset])[0],
            phi_residual=_jsonable([self.phi_residual])[0],
            phi_zero=_jsonable([self.phi_zero])[0], p_tol=self.p_tol,
            phi_start=c.phi_start, phi_max=c.phi_max,
            pressure_max=float(self.pressure.max()),
            limit_fraction_max=float(self.limit_fraction.max()),
            loading=dict(phi=_jsonable(self.phi[load]), pressure=_jsonable(self.pressure[load]),
                         limit_fraction=_jsonable(self.limit_fraction[load]),
                         coordination=_jsonable(self.coordination[load]),
                         k_eff=_jsonable(self.k_eff[load])),
            unloading=dict(phi=_jsonable(self.phi[~load]), pressure=_jsonable(self.pressure[~load]),
                           limit_fraction=_jsonable(self.limit_fraction[~load]),
                           coordination=_jsonable(self.coordination[~load]),
                           k_eff=_jsonable(self.k_eff[~load])),
            steps=self.steps, wall_time=self.wall_time)


def _crossing(f, p, level, k):
    """phi where p crosses ``level`` between points k and k + 1 (linear interpolation)."""
    return float(f[k] + (f[k + 1] - f[k]) * (level - p[k]) / (p[k + 1] - p[k]))


def _first_fall(f, p, level):
    """phi where the sequence p first falls to ``level`` or below (nan if never)."""
    hit = np.flatnonzero(p <= level)
    if not hit.size:
        return math.nan
    k = hit[0]
    return float(f[0]) if k == 0 else _crossing(f, p, level, k - 1)


def _effective_stiffness(phi, pressure, z, loading, d0):
    """Contact stiffness seen by the packing, ``k_eff = 3 pi d0 (dP/dphi) / Z``, N/m.

    For N grains of diameter d0 with Z contacts each, the virial pressure is
    P = phi Z f / (pi d0^2) (f: mean normal force); an affine compression
    dphi changes each overlap by d0 dphi / (3 phi), so dP = Z k dphi / (3 pi d0)
    for contacts of stiffness k. Non-affine relaxation makes k_eff smaller
    than the contact stiffness, but it moves from the plastic k1 towards the
    limit kp as contacts reach dmax >= delta_p. Centred differences along each
    branch; nan at the branch ends and where Z = 0.
    """
    out = np.full(phi.size, np.nan)
    for mask in (loading, ~loading):
        idx = np.flatnonzero(mask)
        for a, b, c in zip(idx[:-2], idx[1:-1], idx[2:]):
            if z[b] > 0 and phi[c] != phi[a]:
                out[b] = 3 * np.pi * d0 * (pressure[c] - pressure[a]) / (phi[c] - phi[a]) / z[b]
    return out


def compact(cfg: CompactConfig | None = None, *, progress=False, log=None,
            **overrides) -> CompactResult:
    """Compress a sticky packing from ``phi_start`` to ``phi_max`` and unload it.

    Returns the pressure at each volume step and the contact state. The limit
    branch fraction is the share of contacts whose history overlap dmax
    (compute pair/local p2) has reached ``delta_p = kp/(kp-k1) phi_f a12``
    (eq. 11): those contacts un- and reload on kp, the stiffest branch.

    Irreversibility is read at one pressure level, ``p_tol`` = 1 % of the
    peak pressure (well above the +-50 Pa fluctuations of a sticky network of
    a few hundred grains near zero load): ``phi_onset`` is where the loading
    pressure rises through it for good, ``phi_residual`` where the unloading
    pressure first falls through it (linear interpolation between steps). The
    compacted packing stops carrying load at ``phi_residual > phi_onset``; below
    ``phi_zero`` (pressure through 0) it is held in tension by adhesion.
    """
    from ..engines.lammps import open_lammps  # noqa: PLC0415

    if cfg is None:
        cfg = CompactConfig(**overrides)
    elif overrides:
        cfg = replace(cfg, **overrides)
    t0 = time.perf_counter()
    up, down = cfg.schedule()
    targets = np.concatenate([up, down])
    loading = np.concatenate([np.ones(up.size, bool), np.zeros(down.size, bool)])
    # every run is a whole number of half relaxations, so that fix ave/time
    # (whose output steps are multiples of `half` in absolute steps) closes
    # its average exactly at the end of each relaxation
    half = max(1, int(round(0.5 * cfg.relax_time / cfg.dt)))
    n_rel = 2 * half
    n_def = half * max(1, int(math.ceil(cfg.deform_time / cfg.dt / half)))
    n_gas = half * max(1, int(math.ceil(20 * cfg.deform_time / cfg.dt / half)))
    p = cfg.params
    lmp = open_lammps(log=log)
    phis, press, lim, coord, ovl = [], [], [], [], []
    steps = 0
    try:
        lmp.commands_string(compact_input(cfg))
        if lmp.get_natoms() != cfg.n:
            raise ValueError(f"random insertion created {lmp.get_natoms()} of {cfg.n} grains; "
                               "lower phi_gas")
        _, _, _, r = _atoms(lmp)
        solid = float(_sphere_volume(r).sum())
        radius_of = r  # id-sorted; ids are 1..n
        lmp.command(f"fix mc_pavg all ave/time 1 {half} {half} c_mc_press")
        lmp.command(f"thermo {n_rel}")
        # from the gas straight to phi_start (few contacts on the way)
        bar = _progress(targets.size + 1, "compaction", progress, "step")
        for k, target in enumerate(np.concatenate([[up[0]], targets])):
            vol = float(lmp.get_thermo("vol"))
            scale = float((solid / float(target) / vol) ** (1.0 / 3.0))
            ndef = n_def if k > 0 else n_gas
            lmp.command(f"fix mc_deform all deform 1 x scale {scale!r} y scale {scale!r} "
                        f"z scale {scale!r} remap x")
            lmp.command(f"run {ndef} post no")
            lmp.command("unfix mc_deform")
            lmp.command(f"run {n_rel} post no")
            steps += ndef + n_rel
            if bar is not None:
                bar.update(1)
            if k == 0:
                continue
            vol = float(lmp.get_thermo("vol"))
            phis.append(solid / vol)
            press.append(float(lmp.extract_fix("mc_pavg", 0, 0)))
            pair_ids, delta, dmax = _pairs(lmp)
            if delta.size:
                ri = radius_of[pair_ids[:, 0] - 1]
                rj = radius_of[pair_ids[:, 1] - 1]
                a12 = 2 * ri * rj / (ri + rj)
                lim.append(float(np.mean(dmax >= p.delta_p(a12) * (1 - 1e-12))))
                ovl.append(float(np.mean(delta / a12)))
            else:
                lim.append(0.0)
                ovl.append(0.0)
            coord.append(2.0 * delta.size / cfg.n)
            if bar is not None:
                bar.set_postfix_str(f"phi = {phis[-1]:.3f}, P = {press[-1]:.3g} Pa")
        if bar is not None:
            bar.close()
    finally:
        lmp.close()
    phi = np.array(phis)
    pressure = np.array(press)
    coordination_ = np.array(coord)
    p_tol = 1e-2 * float(pressure.max())
    lp, lf = pressure[loading], phi[loading]
    # onset: where the loading pressure rises through p_tol for good (a sticky
    # network at low density has small pressure fluctuations of either sign)
    below = np.flatnonzero(lp <= p_tol)
    if below.size == 0:
        onset = float(lf[0])
    elif below[-1] + 1 < lp.size:
        onset = _crossing(lf, lp, p_tol, below[-1])
    else:
        onset = math.nan
    # residual: where the unloading branch (from phi_max down) first falls
    # through p_tol; zero: through 0
    un_f = np.concatenate([lf[-1:], phi[~loading]])
    un_p = np.concatenate([lp[-1:], pressure[~loading]])
    residual = _first_fall(un_f, un_p, p_tol)
    zero = _first_fall(un_f, un_p, 0.0)
    return CompactResult(
        config=cfg, phi=phi, pressure=pressure, loading=loading,
        limit_fraction=np.array(lim), coordination=coordination_,
        mean_overlap=np.array(ovl), k_eff=_effective_stiffness(phi, pressure, coordination_,
                                                                loading, 2 * cfg.radius),
        phi_onset=onset, phi_residual=residual, phi_zero=zero, p_tol=p_tol,
        wall_time=time.perf_counter() - t0, steps=steps)
