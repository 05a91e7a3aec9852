"""What the many-grain scenes share: grains and contact, LAMMPS lines, reading LAMMPS back.

The scenes (:mod:`~mesocontact.scenes.packing`, :mod:`~mesocontact.scenes.compaction`)
each write the LAMMPS input text for exactly what they need and run it in-process;
their configurations derive from :class:`_Grains`.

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

Time step
---------
``dt = t_c / steps_per_tc`` with t_c the shortest contact time of the
scene (stiffest branch kp, lightest pair of grains, tangential spring and
damping included: :meth:`Params.recommended_dt` gives t_c/50, the
LAMMPS warning fires above t_c/20).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import REFERENCE_DENSITY, REFERENCE_RADIUS, Params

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


def _progress(total, desc, progress, unit):
    if not progress:
        return None
    from tqdm import tqdm  # noqa: PLC0415

    return tqdm(total=total, desc=desc, leave=False, unit=unit)
