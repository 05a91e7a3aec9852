"""``mesocontact.ase.LudingCalculator``: ASE forces are those of ``pair_style gran/luding``.

* Same state, same forces (docs/model.md secs. 4-7): along a prescribed path of a
  polydisperse cluster that visits every branch (loading, un/reloading, tensile,
  non-contact adhesion, the kp limit beyond delta_p), both backends give the
  forces and the energy (sec. 7, = thermo pe) that LAMMPS gives when driven
  directly here (scatter x, v; ``run 1 pre no post no`` without an integrator;
  ``run 0 post no`` for a velocity-only change), to 1e-12 relative (measured:
  <= ~1e-15).
* Dynamics (sec. 8): ``ase.md.verlet.VelocityVerlet`` with the calculator gives
  the coefficient of restitution (eq. 16a) of ``impact(engine="lammps")`` at
  equal dt to 1e-9 (measured ~1e-15), in SI and in ASE units.
* History (sec. 3): committed once per configuration; repeated or
  velocity-only evaluations read it without advancing it.
"""

import numpy as np
import pytest
from ase import Atoms, units
from ase.md.verlet import VelocityVerlet

from mesocontact import Params, impact
from mesocontact.ase import LudingCalculator
from mesocontact.engines.lammps import TwoGrainSetup, open_lammps
from mesocontact.params import sphere_mass
from mesocontact.params import reduced_mass
from mesocontact.engines.reference import ReferenceEngine

A = 1.1e-3                                   # paper's radius, m (docs/model.md sec. 9)
RHO = 2000.0                                 # kg/m^3
VP = 0.2912                                  # plastic limit velocity of two reference grains
WIDE = dict(fa=1e-4, kca=10.0)               # |delta_a| = 1e-5 m
STICKY = Params.reference(damping=5e-3, adhesion="reversible", **WIDE)
BACKENDS = ("reference", "lammps")


# ------------------------------------------------------------------ the cluster
def _cluster(periodic):
    """10 polydisperse grains (radii 0.8-1.2 A) on a jittered lattice, touching."""
    rng = np.random.default_rng(7)
    grid = np.array([[i, j, k] for i in range(3) for j in range(2) for k in range(2)][:10], float)
    radius = A * rng.uniform(0.8, 1.2, len(grid))
    x = grid * 2.0 * A + rng.normal(0.0, 0.02 * A, grid.shape)
    cell = np.diag([16 * A, 16 * A, 0.0]) if periodic else np.zeros((3, 3))
    if periodic:                              # straddle the x and y boundaries
        x -= np.array([2.5 * A, 1.0 * A, 0.0])
    return x, radius, cell


def _path(x0, n=30):
    """Compress to 97 % (some pairs beyond delta_p), then release to 101.5 %
    (tensile branch, then non-contact adhesion), with a random walk on top."""
    rng = np.random.default_rng(3)
    c = x0.mean(axis=0)
    s = np.concatenate([np.linspace(1.0, 0.97, n // 2), np.linspace(0.97, 1.015, n - n // 2)])
    walk = np.cumsum(rng.normal(0.0, 1.5e-6, (n,) + x0.shape), axis=0)
    xs = c + (x0 - c) * s[:, None, None] + walk
    vs = rng.normal(0.0, 0.1, xs.shape)
    ws = rng.normal(0.0, 50.0, xs.shape)      # omega, 1/s (friction only)
    return xs, vs, ws


def _atoms(x, radius, cell, v=None, omega=None, mass=None):
    pbc = np.any(cell != 0.0, axis=1)
    at = Atoms(f"H{len(x)}", positions=x, cell=cell, pbc=pbc)
    at.set_array("radius", radius)
    at.set_masses(sphere_mass(radius, RHO) if mass is None else mass)
    at.set_velocities(np.zeros_like(x) if v is None else v)
    if omega is not None:
        at.set_array("omega", omega)
    return at


class _DirectLammps:
    """LAMMPS driven by hand: the states are imposed, no time integration."""

    def __init__(self, p, x, radius, cell, dt):
        pbc = np.any(cell != 0.0, axis=1)
        self.n = len(x)
        self.lmp = open_lammps()
        lo = [0.0 if pbc[k] else x[:, k].min() - 4 * A for k in range(3)]
        hi = [cell[k, k] if pbc[k] else x[:, k].max() + 4 * A for k in range(3)]
        xw = self._wrap(x, cell)
        num = lambda a: " ".join(repr(float(c)) for c in a)                # noqa: E731
        cmds = ["units si", "atom_style sphere", "atom_modify map array",
                "boundary " + " ".join("p" if q else "m" for q in pbc), "comm_modify vel yes",
                "region b block " + num(np.ravel(list(zip(lo, hi)))), "create_box 1 b"]
        for i in range(self.n):
            cmds += [f"create_atoms 1 single {num(xw[i])} units box",
                     f"set atom {i + 1} diameter {float(2 * radius[i])!r}",
                     f"set atom {i + 1} mass {float(sphere_mass(radius[i], RHO))!r}"]
        cmds += ["neighbor 1e-4 bin", "neigh_modify every 1 delay 0 check yes",
                 "pair_style gran/luding", f"pair_coeff * * {p.pair_coeff()}",
                 f"timestep {float(dt)!r}", "run 0 post no"]
        self.lmp.commands_list(cmds)
        self.cell = cell

    @staticmethod
    def _wrap(x, cell):
        x = np.array(x, float)
        for k in range(3):
            if cell[k, k] > 0.0:
                x[:, k] = np.mod(x[:, k], cell[k, k])
        return x

    def _put(self, name, a):
        a = np.ascontiguousarray(a, float).ravel()
        self.lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(a))

    def state(self, x, v, omega, real_step=True):
        """Forces, pe and torques at (x, v, omega): a real step, or a setup."""
        self._put("x", self._wrap(x, self.cell))
        self._put("v", v)
        self._put("omega", omega)
        self.lmp.command("run 1 pre no post no" if real_step else "run 0 post no")
        got = lambda name: np.ctypeslib.as_array(                       # noqa: E731
            self.lmp.gather_atoms(name, 1, 3)).reshape(self.n, 3).copy()
        return got("f"), self.lmp.get_thermo("pe"), got("torque")

    def close(self):
        self.lmp.close()


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _params_cases():
    return [("sticky-damped", STICKY, None),
            ("sqrt-jumpin", Params.reference(damping=2e-3, unloading="sqrt", adhesion="jumpin",
                                             **WIDE), None),
            ("friction", Params.reference(damping=5e-3, adhesion="reversible",
                                          kt=40.0, mu=0.4, gamma_t=1e-3, **WIDE), 2e-6),
            # rolling and twisting resistance (docs/model.md sec. 12): their springs are
            # committed history too, and their torques join the "torques"
            ("rolling", Params.reference(damping=5e-3, adhesion="reversible", kt=40.0, mu=0.4,
                                         gamma_t=1e-3, kr=20.0, mu_r=0.1, gamma_r=5e-4,
                                         ko=10.0, mu_o=0.05, gamma_o=2e-4, **WIDE), 2e-6)]


CASES = {name: (p, dt) for name, p, dt in _params_cases()}


@pytest.mark.parametrize("periodic", [False, True], ids=["open", "periodic"])
@pytest.mark.parametrize("name", list(CASES))
def test_forces_equal_lammps_along_a_path_through_every_branch(name, periodic):
    """Both backends against LAMMPS at every state of the path (docs/model.md secs.
    4-7), plus a velocity-only change at one state (setup-like, sec. 3): forces,
    energy and torques to 1e-12 relative (measured <= ~1e-15); the branches
    1-4 and the kp limit are visited (checked with the reference engine)."""
    p, dt = CASES[name]
    x0, radius, cell = _cluster(periodic)
    xs, vs, ws = _path(x0)
    fric = dt is not None
    at = {b: _atoms(x0, radius, cell) for b in BACKENDS}
    for b in BACKENDS:
        at[b].calc = LudingCalculator(p, backend=b, dt=dt, velocity_changes="recompute")
    direct = _DirectLammps(p, x0, radius, cell, dt or 1e-6)
    box = [(0.0, cell[k, k]) if cell[k, k] > 0 else None for k in range(3)]
    eng = ReferenceEngine(x0, np.zeros_like(x0), radius, sphere_mass(radius, RHO), p,
                          dt or 1e-6, box=box, skin=0.0)
    hist, xi, branches, beyond, across = {}, {}, set(), False, 0
    worst = 0.0
    try:
        for k, (x, v, w) in enumerate(zip(xs, vs, ws)):
            w = w if fric else np.zeros_like(w)
            f_l, pe_l, t_l = direct.state(x, v, w)
            xw = direct._wrap(x, cell)        # ASE sees wrapped positions: minimum image
            for b in BACKENDS:
                at[b].positions = xw
                at[b].set_velocities(v)
                if fric:
                    at[b].set_array("omega", w)
                worst = max(worst, _rel(at[b].get_forces(), f_l))
                assert abs(at[b].get_potential_energy() - pe_l) <= 1e-12 * abs(pe_l)
                if fric:
                    worst = max(worst, _rel(at[b].calc.get_torques(), t_l))
            ev = eng.evaluate(x, v, hist, True, **(dict(omega=w, xi=xi) if fric else {}))
            hist, xi = ev.history_new, ev.xi_new if fric else {}
            branches |= set(ev.branch.tolist())
            a12 = 2 * radius[ev.index[:, 0]] * radius[ev.index[:, 1]] / \
                (radius[ev.index[:, 0]] + radius[ev.index[:, 1]])
            beyond |= bool(np.any(ev.dmax >= p.delta_p(a12)))
            d = np.abs(xw[ev.index[:, 0]] - xw[ev.index[:, 1]])
            across += int(np.sum(np.any(d > 8 * A, axis=1)))       # paired through the boundary
            if k == 20:                       # same positions, new velocities: a setup
                v2 = -0.5 * v
                f_l, pe_l, t_l = direct.state(x, v2, w, real_step=False)
                for b in BACKENDS:
                    n_before = at[b].calc.ncommits
                    at[b].set_velocities(v2)
                    worst = max(worst, _rel(at[b].get_forces(), f_l))
                    assert at[b].calc.ncommits == n_before
    finally:
        direct.close()
        for b in BACKENDS:
            at[b].calc.close()
    assert worst <= 1e-12
    assert {1, 2, 3, 4} <= branches
    assert beyond
    assert (across > 0) == periodic


def test_backends_agree_on_history():
    """The two backends report the same dmax per pair (sec. 3) along the path."""
    x0, radius, cell = _cluster(False)
    xs, vs, _ = _path(x0, 16)
    at = {b: _atoms(x0, radius, cell) for b in BACKENDS}
    for b in BACKENDS:
        at[b].calc = LudingCalculator(STICKY, backend=b)
    for x, v in zip(xs, vs):
        for b in BACKENDS:
            at[b].positions = x
            at[b].set_velocities(v)
            at[b].get_forces()
        h_r, h_l = at["reference"].calc.history, at["lammps"].calc.history
        assert h_r.keys() == h_l.keys() and h_r
        assert all(abs(h_r[k] - h_l[k]) <= 1e-12 * h_r[k] for k in h_r)
    at["lammps"].calc.close()


# ------------------------------------------------------------------- impacts
def _ase_impact(p, v_inf, dt, backend, ase_units=False, **kw):
    """Head-on impact from TwoGrainSetup.initial_state() (impact()'s start),
    integrated by VelocityVerlet until the pair has left the interaction range:
    e = v_f^inf / v_i^inf (eq. 16a) from the relative normal velocity."""
    m = sphere_mass(A, RHO)
    (x1, x2), (v1, v2) = TwoGrainSetup(p, A, A, m, m, v_inf, dt).initial_state()
    L, M, T = (units.m, units.kg, units.second) if ase_units else (1.0, 1.0, 1.0)
    at = Atoms("H2", positions=np.array([[x1, 0, 0], [x2, 0, 0]]) * L)
    at.set_array("radius", np.array([A, A]) * L)
    at.set_masses(np.array([m, m]) * M)
    at.set_velocities(np.array([[v1, 0, 0], [v2, 0, 0]]) * L / T)
    at.calc = LudingCalculator(p, backend=backend, units="ase" if ase_units else "si", **kw)
    dyn = VelocityVerlet(at, timestep=dt * T)
    touched = False
    for step in range(1, 5000):
        dyn.run(1)
        d = at.positions[0] - at.positions[1]
        r = np.sqrt(d @ d)
        vn = -(at.get_velocities()[0] - at.get_velocities()[1]) @ d / r * T / L
        delta = 2 * A - r / L
        touched |= delta > 0.0
        if touched and delta <= p.delta_a and vn < 0.0:
            assert at.calc.ncommits == step + 1           # one history commit per step
            at.calc.close()
            return -vn / v_inf
    raise AssertionError("no separation")


IMPACTS = {"elastoplastic-chi0.3": (Params.reference(), 0.3 * VP),
           "elastoplastic-chi2": (Params.reference(), 2.0 * VP),
           "sticky-damped": (STICKY, 0.6)}


@pytest.mark.parametrize("name", list(IMPACTS))
@pytest.mark.parametrize("backend", BACKENDS)
def test_velocity_verlet_impact_gives_the_lammps_restitution(name, backend):
    """e (eq. 16a) of VelocityVerlet + LudingCalculator equals impact(engine=
    "lammps") at equal dt to 1e-9 (measured <= 8e-15). With damping this needs
    velocity_changes="cached", the default (ASE's caching, LAMMPS's
    F(x_n, v_{n-1/2}) in the first half kick); "recompute" re-evaluates after
    the last half kick and differs at O(dt) (measured 7.2e-4, LAMMPS itself is
    6e-4 from the exact e at this dt)."""
    p, v = IMPACTS[name]
    dt = p.recommended_dt(reduced_mass(sphere_mass(A, RHO), sphere_mass(A, RHO)))
    e_lmp = impact(p, A, RHO, v, engine="lammps", dt=dt).e
    assert 0.0 < e_lmp < 1.0
    assert abs(_ase_impact(p, v, dt, backend) - e_lmp) <= 1e-9
    e_recompute = _ase_impact(p, v, dt, backend, velocity_changes="recompute")
    if p.damping == 0.0:
        assert abs(e_recompute - e_lmp) <= 1e-9
    else:
        assert 1e-6 < abs(e_recompute - e_lmp) < 3e-3


# --------------------------------------------------------------------- units
def test_ase_units_give_the_same_physics_as_si():
    """units="ase" (Angstrom, amu, eV, ASE time) is units="si" converted: the
    same forces (eV/Angstrom = N * J->eV / m->Angstrom) and energy along the
    path to 1e-12 relative, and the same restitution of an impact to 1e-9."""
    x0, radius, cell = _cluster(True)
    xs, vs, _ = _path(x0, 12)
    L, M, T, E = units.m, units.kg, units.second, units.J
    si = _atoms(x0, radius, cell)
    si.calc = LudingCalculator(STICKY)
    au = _atoms(x0 * L, radius * L, cell * L, mass=sphere_mass(radius, RHO) * M)
    au.calc = LudingCalculator(STICKY, units="ase")
    for x, v in zip(xs, vs):
        si.positions, au.positions = x, x * L
        si.set_velocities(v)
        au.set_velocities(v * L / T)
        assert _rel(au.get_forces() / (E / L), si.get_forces()) <= 1e-12
        assert abs(au.get_potential_energy() / E - si.get_potential_energy()) <= \
            1e-12 * abs(si.get_potential_energy())
    p, v = IMPACTS["sticky-damped"]
    dt = p.recommended_dt(0.5 * sphere_mass(A, RHO))
    e_si = _ase_impact(p, v, dt, "reference", velocity_changes="cached")
    e_au = _ase_impact(p, v, dt, "reference", ase_units=True, velocity_changes="cached")
    assert abs(e_si - e_au) <= 1e-9


# ------------------------------------------------------------------- history
@pytest.mark.parametrize("backend", BACKENDS)
def test_history_is_committed_once_per_configuration(backend):
    """Repeated get_forces at one configuration: identical results, no commit
    (sec. 3: setup evaluations never write history). New momenta at the same
    positions: the damping force changes by exactly gamma_n * d(vn) (sec. 6)
    and dmax does not. The next configuration then gives the forces of a
    calculator that saw each configuration once."""
    x = np.array([[0.0, 0.0, 0.0], [2 * A - 2e-5, 0.0, 0.0]])
    v = np.array([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]])
    at = _atoms(x, np.array([A, A]), np.zeros((3, 3)), v)
    at.calc = calc = LudingCalculator(STICKY, backend=backend, velocity_changes="recompute")
    ref = _atoms(x, np.array([A, A]), np.zeros((3, 3)), v)
    ref.calc = LudingCalculator(STICKY, backend=backend, velocity_changes="recompute")
    f1 = at.get_forces()
    ref.get_forces()
    h1 = calc.history
    assert calc.ncommits == 1 and h1 == {(0, 1): pytest.approx(2e-5, rel=1e-9)}
    f2 = at.get_forces()
    assert np.array_equal(f1, f2) and calc.ncommits == 1 and calc.history == h1
    at.set_velocities(np.zeros_like(v))                   # vn: 0.1 -> 0
    f3 = at.get_forces()
    assert calc.ncommits == 1 and calc.history == h1
    assert f3[0, 0] - f1[0, 0] == pytest.approx(STICKY.damping * 0.1, rel=1e-9)
    x_next = x + np.array([[-3e-6, 0, 0], [3e-6, 0, 0]])        # unloading
    for a in (at, ref):
        a.positions = x_next
        a.set_velocities(np.zeros_like(v))
    assert np.array_equal(at.get_forces(), ref.get_forces())
    assert calc.ncommits == 2 and calc.history == ref.calc.history == h1   # dmax kept
    calc.reset_history()
    assert calc.history == {}
    assert at.get_forces()[0, 0] == pytest.approx(-(STICKY.k1 * 1.4e-5 - STICKY.fa), rel=1e-9)
    for a in (at, ref):
        a.calc.close()


def test_cached_mode_keeps_results_when_only_momenta_change():
    """velocity_changes="cached" (the default) is ASE's rule: momenta are not
    part of the state; calc.reset() gives the new damping force."""
    x = np.array([[0.0, 0.0, 0.0], [2 * A - 2e-5, 0.0, 0.0]])
    v = np.array([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]])   # approaching: vn = 0.1 m/s
    at = _atoms(x, np.array([A, A]), np.zeros((3, 3)), v)
    at.calc = LudingCalculator(STICKY)
    f1 = at.get_forces()
    at.set_velocities(np.zeros((2, 3)))
    assert np.array_equal(at.get_forces(), f1)
    at.calc.reset()
    assert at.get_forces()[0, 0] - f1[0, 0] == pytest.approx(STICKY.damping * 0.1, rel=1e-9)


# -------------------------------------------------------------------- errors
def test_clear_errors_for_missing_radius_and_non_orthorhombic_cells():
    x = np.array([[0.0, 0.0, 0.0], [2 * A, 0.0, 0.0]])
    at = Atoms("H2", positions=x)
    at.set_masses([1e-5, 1e-5])
    at.calc = LudingCalculator(STICKY)
    with pytest.raises(ValueError, match=r"arrays\['radius'\] is missing"):
        at.get_forces()
    at.set_array("radius", np.array([A, 0.0]))
    with pytest.raises(ValueError, match=r"arrays\['radius'\] must hold .* > 0"):
        at.get_forces()
    at.set_array("radius", np.array([A, A]))
    at.set_cell([[20 * A, 0, 0], [5 * A, 20 * A, 0], [0, 0, 20 * A]])
    at.pbc = True
    with pytest.raises(ValueError, match="orthorhombic"):
        at.get_forces()
    at.set_cell(np.diag([3 * A, 20 * A, 20 * A]))
    with pytest.raises(ValueError, match="twice the largest cutoff"):
        at.get_forces()
    at.set_cell(np.diag([20 * A, 20 * A, 20 * A]))
    assert at.get_forces().shape == (2, 3)
    with pytest.raises(ValueError, match="backend"):
        LudingCalculator(STICKY, backend="gromacs")
    with pytest.raises(ValueError, match="units"):
        LudingCalculator(STICKY, units="cgs")
    with pytest.raises(ValueError, match="dt"):
        LudingCalculator(Params.reference(kt=40.0, mu=0.4, gamma_t=0.0))
