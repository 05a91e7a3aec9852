"""Poured beds against the Bond number, with and without rolling resistance, over seeds.

:func:`pack_sweep` runs :func:`mesocontact.scenes.packing.pack` for every
(rolling mu_r, Bond number, seed) of a grid and collects the packing fraction
and the coordination of each bed into a :class:`PackSweep` (arrays indexed
``[rolling, bond, seed]``, means and seed-to-seed standard deviations). The
figure is :func:`mesocontact.plots.packing.plot_pack_sweep`, the command line
``mesocontact pack --bond B [B ...] --rolling MU_R [MU_R ...] --seed S [S ...]``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ...engines.processes import in_processes, process_count
from ...engines.threads import thread_count
from .packing import PackConfig, pack

__all__ = ["PackSweep", "pack_sweep"]


@dataclass
class PackSweep:
    """Packing fraction and coordination of poured beds, ``[rolling, bond, seed]``.

    ``config`` is the bed every run starts from (its ``bond``, ``rolling``
    and ``seed`` replaced by those of the grid); ``settled`` flags the runs
    that settled before the time cap; ``wall_time`` is the whole sweep's, s.
    """

    config: PackConfig
    bonds: np.ndarray              # (nb,)
    rollings: np.ndarray           # (nr,)
    seeds: np.ndarray              # (ns,)
    packing_fraction: np.ndarray   # (nr, nb, ns)
    coordination: np.ndarray       # (nr, nb, ns), rattlers excluded
    n_slab: np.ndarray             # (nr, nb, ns): grains in the measurement slab
    settled: np.ndarray            # (nr, nb, ns) bool
    wall_time: float
    runs: list = field(default_factory=list, repr=False)   # every run's summary()

    @staticmethod
    def _std(a):
        return a.std(axis=-1, ddof=1) if a.shape[-1] > 1 else np.full(a.shape[:-1], np.nan)

    @property
    def phi_mean(self) -> np.ndarray:
        return self.packing_fraction.mean(axis=-1)

    @property
    def phi_std(self) -> np.ndarray:
        """Seed-to-seed standard deviation (ddof = 1; NaN for one seed)."""
        return self._std(self.packing_fraction)

    @property
    def z_mean(self) -> np.ndarray:
        return self.coordination.mean(axis=-1)

    @property
    def z_std(self) -> np.ndarray:
        return self._std(self.coordination)

    def summary(self) -> dict:
        c = self.config
        return dict(
            command="pack", sweep=True, n=c.n, floor_cells=c.floor_cells, box=c.box, mu=c.mu,
            twisting=c.twisting, bonds=self.bonds.tolist(), rollings=self.rollings.tolist(),
            seeds=self.seeds.tolist(), packing_fraction=self.packing_fraction.tolist(),
            coordination=self.coordination.tolist(), phi_mean=self.phi_mean.tolist(),
            phi_std=self.phi_std.tolist(), z_mean=self.z_mean.tolist(),
            z_std=self.z_std.tolist(), n_slab=self.n_slab.tolist(),
            settled=bool(self.settled.all()), wall_time=self.wall_time, runs=self.runs)


def pack_sweep(bonds, rollings=(0.0,), seeds=(1,), cfg: PackConfig | None = None, *,
               progress=None, log=None, threads=None, jobs=1, **overrides) -> PackSweep:
    """Pour a bed for every rolling coefficient, Bond number and seed.

    Parameters
    ----------
    bonds, rollings, seeds : sequences
        Bond numbers Bo = fa / (m0 g), rolling coefficients mu_r (0: no rolling
        resistance) and random seeds of the grid.
    cfg : PackConfig, optional
        The bed (``overrides`` as for :func:`pack`); its ``bond``, ``rolling`` and
        ``seed`` are replaced run by run.
    progress : callable, optional
        Called after each run with ``(k, total, PackResult)``.
    log : str, optional
        LAMMPS log file of the last run (the grid's last bed).
    threads : int, optional
        OpenMP threads of each run (:func:`~mesocontact.scenes.packing.pack`).
    jobs : int or None
        Beds poured at once, each in a process of its own (1: one after the
        other in this process; None: as many as the cores available hold
        runs of ``threads`` threads, at most one per bed).  Every bed comes out
        the same whatever ``jobs`` is: a bed is one LAMMPS run either way.
        Its warnings reach the caller as warnings naming the bed.  More than
        one job starts fresh Python processes (``spawn``), which import the
        calling script's ``__main__``: a script needs the ``if __name__ ==
        "__main__":`` guard (the command line has it).
    """
    cfg = PackConfig(**overrides) if cfg is None else replace(cfg, **overrides)
    bonds = np.asarray(bonds, dtype=float)
    rollings = np.asarray(rollings, dtype=float)
    seeds = np.asarray(seeds, dtype=int)
    if min(bonds.size, rollings.size, seeds.size) == 0:
        raise ValueError("pack_sweep needs at least one Bond number, rolling coefficient "
                         "and seed")
    shape = (rollings.size, bonds.size, seeds.size)
    phi, z = np.zeros(shape), np.zeros(shape)
    n_slab, settled = np.zeros(shape, dtype=int), np.zeros(shape, dtype=bool)
    # validate the whole grid before the first pour
    grid = [(i, j, k, replace(cfg, rolling=float(r), bond=float(b), seed=int(s)))
            for i, r in enumerate(rollings) for j, b in enumerate(bonds)
            for k, s in enumerate(seeds)]
    jobs = process_count(jobs, len(grid), thread_count(threads, "threads", grains=cfg.n))
    # the LAMMPS log of the last bed only: no two runs write one file
    calls = [(c, log if g == len(grid) - 1 else None, threads)
             for g, (_, _, _, c) in enumerate(grid)]

    def bed(g):
        c = grid[g][3]
        return f"bed mu_r = {c.rolling:g}, Bo = {c.bond:g}, seed {c.seed}"

    results = [None] * len(grid)
    t0 = time.perf_counter()
    for count, (g, res) in enumerate(in_processes(_pour, calls, jobs, label=bed), start=1):
        i, j, k, _ = grid[g]
        results[g] = res
        phi[i, j, k], z[i, j, k] = res.packing_fraction, res.coordination
        n_slab[i, j, k], settled[i, j, k] = res.n_slab, res.settled
        if progress is not None:
            progress(count, len(grid), res)
    runs = [res.summary() for res in results]
    return PackSweep(config=cfg, bonds=bonds, rollings=rollings, seeds=seeds,
                     packing_fraction=phi, coordination=z, n_slab=n_slab, settled=settled,
                     wall_time=time.perf_counter() - t0, runs=runs)


def _pour(cfg, log, threads):
    # module level: a worker process finds it by name
    return pack(cfg, log=log, threads=threads)
