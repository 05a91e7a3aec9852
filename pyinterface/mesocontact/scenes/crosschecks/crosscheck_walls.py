"""The wall part of the crosscheck: ``fix wall/gran/luding`` against the reference's walls.

In the synchronised mode of :mod:`mesocontact.scenes.crosscheck` the reference
evaluates, at each step, the state LAMMPS's force evaluation saw; with walls
(:class:`~mesocontact.engines.walls.PlaneWall`) that state includes each
grain's wall history.  :class:`WallTally` supplies it and compares the wall
output of the two engines step by step:

* history before step n+1: ``dmax`` as LAMMPS's ``contacts`` array reports it
  at the end of step n (the stored value: the fix writes the law's ``dmax``
  there and into its history in a real step; before step 1 the history is
  empty, since setup writes none), jump-in ``touched`` and the springs ``xi``
  (with rolling and twisting resistance ``xi_r``, ``xi_o``) as the
  reference's own previous synchronised evaluation left them (LAMMPS does
  not output them);
* per grain and wall, the ``contacts`` columns delta, dmax (over the wall
  contact's delta_p, a12 = 2 a), k2 and the normal force fn (over the step's
  largest normal force), and the branch codes: the fix reports the branch of
  the step itself, so they must agree (no re-evaluation as for pairs);
* per wall, the global vector: the force the grains exert on it (over the
  sum of the magnitudes of the forces it adds up), the energy (over the
  largest wall energy of the step) and the number of contacts.

Branch visits are counted as for pairs, in (wall, grain)-steps, with the
pseudo-branch 5 for ``dmax > delta_p`` (the kp limit branch).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...engines.walls import WallHistory

__all__ = ["WallCheck", "WallTally", "relative"]

LIMIT = 5                      # pseudo branch code: dmax beyond delta_p (kp limit branch)


def relative(diff, scale):
    """diff / scale, 0 when both vanish, inf for a difference where nothing acts."""
    if scale > 0.0:
        return diff / scale
    return 0.0 if diff == 0.0 else np.inf


@dataclass
class WallCheck:
    """The wall comparison of a crosscheck (all maxima over steps 1..S).

    ``max_fn_rel``: per-grain normal force difference over the step's largest
    normal force; ``max_force_rel``: difference of each wall's global force
    vector over the sum of the force magnitudes on that wall;
    ``max_energy_rel``: wall energy difference over the step's largest wall
    energy; ``max_delta_diff`` (distance), ``max_dmax_rel`` (over delta_p with
    a12 = 2a), ``max_k2_rel``; ``contact_mismatch``: (wall, grain)-steps
    acting (branch != 0) in one engine only; ``ncontact_mismatch``: wall-steps
    whose contact counts differ; branch visits of (wall, grain)-steps per code
    (1-4, 5 = dmax > delta_p) in each engine, distinct (wall, grain) per code
    (LAMMPS), and the branch differences ``{(ref, lammps): count}``; contact
    steps that ``stick`` and ``slip`` (reference); with rolling or twisting
    resistance on a wall, ``limits`` ``{"rolling": (held, on the limit), ...}``
    in contact steps (reference).
    """

    nwalls: int
    max_fn_rel: float
    max_force_rel: float
    max_energy_rel: float
    max_delta_diff: float
    max_dmax_rel: float
    max_k2_rel: float
    contact_mismatch: int
    ncontact_mismatch: int
    branch_lammps: dict
    branch_reference: dict
    branch_grains: dict
    branch_mismatch: dict
    stick: int
    slip: int
    fn_rel: np.ndarray = field(repr=False)          # per step
    contacts: np.ndarray = field(repr=False)        # wall contacts (delta > 0) per step, LAMMPS
    limits: dict = field(default_factory=dict)

    def to_dict(self, names):
        """JSON-ready numbers (``names``: branch code -> name)."""
        return dict(
            nwalls=self.nwalls, max_fn_rel=self.max_fn_rel, max_force_rel=self.max_force_rel,
            max_energy_rel=self.max_energy_rel, max_delta_diff=self.max_delta_diff,
            max_dmax_rel=self.max_dmax_rel, max_k2_rel=self.max_k2_rel,
            contact_mismatch=self.contact_mismatch, ncontact_mismatch=self.ncontact_mismatch,
            branch_lammps={names[k]: v for k, v in self.branch_lammps.items()},
            branch_reference={names[k]: v for k, v in self.branch_reference.items()},
            branch_grains={names[k]: v for k, v in self.branch_grains.items()},
            branch_mismatch={f"ref{a}->lammps{b}": c for (a, b), c in self.branch_mismatch.items()},
            stick=self.stick, slip=self.slip,
            limits={k: dict(held=v[0], on_limit=v[1]) for k, v in self.limits.items()})

    def failures(self, tol, require_branches, names):
        """What failed, as sentences (empty: all agree)."""
        out = []
        for what, val in (("normal force", self.max_fn_rel), ("force on a wall", self.max_force_rel),
                          ("energy", self.max_energy_rel)):
            if not val <= tol:
                out.append(f"walls: max relative {what} difference {val:.3g} > tol {tol:g}")
        if self.contact_mismatch:
            out.append(f"walls: {self.contact_mismatch} (wall, grain)-steps acting in one "
                       "engine only")
        if self.ncontact_mismatch:
            out.append(f"walls: {self.ncontact_mismatch} wall-steps with different contact "
                       "counts")
        if self.branch_mismatch:
            out.append(f"walls: {sum(self.branch_mismatch.values())} (wall, grain)-steps on "
                       "different branches")
        if require_branches:
            for who, counts in (("LAMMPS", self.branch_lammps),
                                ("the reference", self.branch_reference)):
                missing = [names[k] for k, c in counts.items() if c == 0]
                if missing:
                    out.append(f"wall branches never visited ({who}): " + ", ".join(missing))
            for name, (held, on) in self.limits.items():
                if not (held and on):
                    out.append(f"walls: {name} resistance held {held}, on the limit {on} "
                               "(contact steps): both must occur")
        return out

    def format_lines(self, names):
        """Lines for the crosscheck's text report."""
        lines = [
            f"walls ({self.nwalls}, fix wall/gran/luding): max |d fn|/Fmax = "
            f"{self.max_fn_rel:.3e}, force on each wall {self.max_force_rel:.3e}, "
            f"energy {self.max_energy_rel:.3e}",
            f"  max |d delta| = {self.max_delta_diff:.3e} m, max |d dmax| = "
            f"{self.max_dmax_rel:.3e} delta_p, max |d k2|/k2 = {self.max_k2_rel:.3e}; "
            f"acting in one engine only: {self.contact_mismatch}; contact counts differing: "
            f"{self.ncontact_mismatch}",
            f"  wall contacts per step {int(self.contacts.min())}..{int(self.contacts.max())}; "
            f"contact steps sticking {self.stick}, sliding {self.slip}"
            + "".join(f"; {k} held {v[0]}, on the limit {v[1]}" for k, v in self.limits.items()),
            f"{'wall branch visits (wall, grain)-steps':<40} {'LAMMPS':>9} {'reference':>10} "
            f"{'grains':>7}",
        ]
        for k, name in names.items():
            lines.append(f"  {name:<38} {self.branch_lammps[k]:>9} {self.branch_reference[k]:>10} "
                         f"{self.branch_grains[k]:>7}")
        if self.branch_mismatch:
            mm = ", ".join(f"ref {a} / LAMMPS {b}: {c}"
                           for (a, b), c in sorted(self.branch_mismatch.items()))
            lines.append(f"  wall branch code differences: {mm}")
        return lines


class WallTally:
    """Wall histories for, and wall comparisons of, the synchronised evaluations.

    Parameters
    ----------
    scene : Scene
        With ``walls``.
    run : _LammpsRun
        With ``wall_contacts`` and ``wall_vector``.
    steps : int
    """

    def __init__(self, scene, run, steps):
        self.walls = scene.walls
        self.run = run
        nw, n = len(self.walls), scene.n
        # delta_p of each (wall, grain) contact, a12 = 2 a
        self.dp = np.array([[w.params.delta_p(2.0 * a) for a in run.radius] for w in self.walls])
        def springs(on, shape):
            return np.zeros(shape) if on else None
        self.hist = WallHistory(np.zeros((nw, n)), np.zeros((nw, n), np.int8),
                                springs(any(w.friction for w in self.walls), (nw, n, 3)),
                                springs(any(w.params.kr is not None for w in self.walls),
                                        (nw, n, 3)),
                                springs(any(w.params.ko is not None for w in self.walls), (nw, n)))
        self.limits = {name: [0, 0] for name, on in (
            ("rolling", self.hist.xi_r is not None), ("twisting", self.hist.xi_o is not None))
            if on}
        self.per = {k: np.zeros(steps) for k in ("fn", "force", "energy", "delta", "dmax", "k2")}
        self.contacts = np.zeros(steps, np.int64)
        self.blmp = dict.fromkeys(range(1, 6), 0)
        self.bref = dict.fromkeys(range(1, 6), 0)
        self.bgrains = {k: set() for k in range(1, 6)}
        self.bmis = {}
        self.mismatch = self.nc_mismatch = self.stick = self.slip = 0

    def history(self):
        """The wall history LAMMPS holds before the next evaluation."""
        return self.hist

    def add(self, n, ev, fscale):
        """Compare the reference's evaluation of step n+1 with LAMMPS's; advance the history."""
        wc = ev.walls
        lc = self.run.wall_contacts[n + 1]            # (nw, N, 5): delta dmax k2 branch fn
        lv = self.run.wall_vector[n + 1]              # (nw, 5): f (3), energy, ncontact
        ld, lm, lk, lb, lf = (lc[..., c] for c in range(5))
        lb = lb.astype(np.int64)
        rb = wc.branch.astype(np.int64)
        act_l, act_r = lb != 0, rb != 0
        both = act_l & act_r
        self.mismatch += int(np.count_nonzero(act_l != act_r))
        p = self.per
        p["fn"][n] = relative(float(np.max(np.abs(lf - wc.fn), initial=0.0)), fscale)
        p["delta"][n] = float(np.max(np.abs(ld - wc.delta)[both], initial=0.0))
        p["dmax"][n] = float(np.max((np.abs(lm - wc.dmax) / self.dp)[both], initial=0.0))
        c = both & (wc.delta > 0.0)
        p["k2"][n] = float(np.max((np.abs(lk - wc.k2)[c] / wc.k2[c]), initial=0.0))
        dim = wc.force.shape[1]
        dF = np.linalg.norm(lv[:, :dim] - wc.force, axis=1)
        mag = np.abs(wc.fn).sum(axis=1)
        if wc.ft is not None:
            mag = mag + np.linalg.norm(wc.ft, axis=2).sum(axis=1)
        p["force"][n] = max(relative(float(d), float(s)) for d, s in zip(dF, mag))
        p["energy"][n] = relative(float(np.max(np.abs(lv[:, 3] - wc.energy))),
                                   float(np.max(np.abs(wc.energy))))
        self.nc_mismatch += int(np.count_nonzero(lv[:, 4] != wc.ncontact))
        self.contacts[n] = int(np.count_nonzero(ld[act_l] > 0.0))
        nw, ng = lb.shape
        key = np.arange(nw)[:, None] * ng + np.arange(ng)[None, :]
        for b in range(1, 5):
            sel = lb == b
            self.blmp[b] += int(np.count_nonzero(sel))
            self.bref[b] += int(np.count_nonzero(rb == b))
            self.bgrains[b].update(key[sel].tolist())
        lim = act_l & (lm > self.dp)
        self.blmp[LIMIT] += int(np.count_nonzero(lim))
        self.bref[LIMIT] += int(np.count_nonzero(act_r & (wc.dmax > self.dp)))
        self.bgrains[LIMIT].update(key[lim].tolist())
        diff = both & (lb != rb)
        for a, b in zip(rb[diff].tolist(), lb[diff].tolist()):
            self.bmis[a, b] = self.bmis.get((a, b), 0) + 1
        if wc.slip is not None:
            contact = wc.delta > 0.0
            self.slip += int(np.count_nonzero(wc.slip & contact))
            self.stick += int(np.count_nonzero(~wc.slip & contact))
            for name, on in (("rolling", wc.roll_slip), ("twisting", wc.twist_slip)):
                if on is not None:
                    self.limits[name][0] += int(np.count_nonzero(~on & contact))
                    self.limits[name][1] += int(np.count_nonzero(on & contact))
        # LAMMPS's stored history after step n+1 (its contacts array shows dmax as
        # written); touched and xi as the reference wrote them
        h = wc.history
        self.hist = WallHistory(lm.copy(), h.touched, h.xi, h.xi_r, h.xi_o)

    def result(self) -> WallCheck:
        p = self.per
        mx = {k: float(np.max(v, initial=0.0)) for k, v in p.items()}
        return WallCheck(
            nwalls=len(self.walls), max_fn_rel=mx["fn"], max_force_rel=mx["force"],
            max_energy_rel=mx["energy"], max_delta_diff=mx["delta"], max_dmax_rel=mx["dmax"],
            max_k2_rel=mx["k2"], contact_mismatch=self.mismatch,
            ncontact_mismatch=self.nc_mismatch, branch_lammps=self.blmp,
            branch_reference=self.bref,
            branch_grains={k: len(v) for k, v in self.bgrains.items()},
            branch_mismatch=self.bmis, stick=self.stick, slip=self.slip, fn_rel=p["fn"],
            contacts=self.contacts, limits={k: tuple(v) for k, v in self.limits.items()})
