"""A bed poured under gravity onto a rough frozen floor, settled and measured.

:func:`pour_input` writes the LAMMPS input of the pour and :func:`pack` runs it
in-process and measures the bed (packing fraction and coordination in a bulk
slab), returning plain numbers and numpy arrays; :func:`coordination`,
:func:`slab_volume_fraction` and :func:`volume_fraction_profile` are the
measurements. Grains, contact, Bond number and time step:
:mod:`mesocontact.scenes.many_grains`. Plots live in :mod:`mesocontact.plots.packing`,
the command line in :mod:`mesocontact.cli.packing`; the plain-LAMMPS version of
the same scene is ``examples/in.pour``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .many_grains import GRAVITY, _atoms, _Grains, _pairs, _progress, _sphere_volume

__all__ = [
    "PackConfig", "PackResult", "pour_input", "pack",
    "slab_volume_fraction", "volume_fraction_profile", "coordination",
]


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
