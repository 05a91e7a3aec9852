"""Tangential friction, ``pair_coeff ... tangential kt mu gamma_t``, in LAMMPS and the reference.

The law (docs/model.md sec. 10): a linear tangential spring ``xi``
(kept in the tangent plane) with damping, ``f_t = -(kt xi + gamma_t v_t)``,
limited by the adhesion-shifted Coulomb law ``|f_t| <= mu (f_hys + kc delta)``,
acting at the contact point (torques ``-a n x f_t``), integrated with the
rotational degrees of freedom of ``fix nve/sphere``.

What is proved here, each against a closed form or the other engine:

* ``Params``: validation, the pair_coeff string, the mixing rule, the time step;
* ``law.tangential_force``: stick, slip onto the limit, projection, setup;
* full sliding oblique impact: tangential impulse = mu x normal impulse
  (Coulomb), for the centres and for the contact point (with rotation);
* sticking oblique impact: tangential restitution of the spring-dashpot with
  the effective tangential mass m_t = (2/7) mr;
* rolling down an incline (a large frozen grain): 5/7 g sin(theta) below
  tan(theta) = 7 mu / 2, g (sin - mu cos) above; with adhesion the threshold
  moves as the shifted Coulomb bracket f_hys + kc delta predicts;
* energy: ke + rotational ke + pe (with 0.5 kt |xi|^2) conserved to O(dt^2);
* LAMMPS against the reference engine step by step on a packing (forces,
  torques, per-atom energy, which carries |xi|^2), in setup and chunked runs,
  free-running, and newton on/off with 1 and 2 MPI ranks.

Here LAMMPS's tangential spring is compared where it can be recovered from the
forces (two grains, gamma_t = 0: f_t = -kt xi), and through torques and the
per-atom energy (which holds 0.5 kt |xi|^2 of each contact) in packings;
``compute pair/local`` p5-p10 (the tangential force and the spring) are
checked against the law in test_pair_diagnostics.py.
"""

import math
import subprocess

import numpy as np
import pytest

from mesocontact import law, theory
from mesocontact.scenes.crosschecks.crosscheck_scenes import _r, _read_dump, packing_params
from mesocontact.params import Params
from mesocontact.engines.reference import ReferenceEngine

from conftest import child_env, venv_command

A = 1.1e-3                                  # reference radius, m (docs/model.md sec. 9)
RHO = 2000.0                                # kg/m^3
M = RHO * 4.0 / 3.0 * np.pi * A ** 3        # 1.115e-5 kg
MR = M / 2.0
G = 9.81
NCOL = 17   # id x y z vx vy vz fx fy fz omegax omegay omegaz tqx tqy tqz c_pe


# =============================================================== Params
def test_params_friction_fields_validate_and_default_off():
    """Friction is optional and off by default; kt > 0, mu >= 0, gamma_t >= 0; all three or none."""
    p = Params.reference()
    assert p.kt is None and p.tangential is None
    q = Params.reference(kt=40.0, mu=0.5, gamma_t=0.0)
    assert q.tangential == (40.0, 0.5, 0.0) and isinstance(q.mu, float)
    assert Params.reference(kt=40, mu=0, gamma_t=1e-3).mu == 0.0
    for kw, word in [(dict(kt=0.0, mu=0.5, gamma_t=0.0), "kt"),
                     (dict(kt=-1.0, mu=0.5, gamma_t=0.0), "kt"),
                     (dict(kt=40.0, mu=-0.1, gamma_t=0.0), "mu"),
                     (dict(kt=40.0, mu=0.5, gamma_t=-1e-3), "gamma_t"),
                     (dict(kt=40.0, mu=float("nan"), gamma_t=0.0), "mu"),
                     (dict(kt=40.0, mu=0.5), "gamma_t"),
                     (dict(mu=0.5), "kt")]:
        with pytest.raises(ValueError, match=word):
            Params.reference(**kw)


def test_params_pair_coeff_emits_tangential_and_round_trips():
    """docs/pair_gran_luding.md: ``pair_coeff I J ... tangential kt mu gamma_t``, numbers exact."""
    p = Params.reference(damping=5e-3, adhesion="reversible", fa=5e-7,
                         kt=100.0 / 3.5, mu=0.5, gamma_t=1e-3)
    s = p.pair_coeff()
    assert s.endswith(f" tangential {100.0 / 3.5!r} 0.5 0.001")
    words = s.split()
    k = words.index("tangential")
    assert tuple(float(w) for w in words[k + 1:k + 4]) == p.tangential
    assert "tangential" not in Params.reference().pair_coeff()


def test_params_mixing_kt_gamma_t_harmonic_mu_arithmetic():
    """Mixing: kt and gamma_t harmonic, mu arithmetic; friction on or off must agree."""
    a = Params.reference(kt=40.0, mu=0.2, gamma_t=1e-3)
    b = Params.reference(kt=10.0, mu=0.6, gamma_t=0.0)
    m = a.mixed(b)
    assert m.kt == pytest.approx(2 * 40 * 10 / 50, rel=1e-15)
    assert m.mu == pytest.approx(0.4, rel=1e-15)
    assert m.gamma_t == 0.0
    assert b.mixed(a) == m and a.mixed(a) == a
    assert Params.reference().mixed(Params.reference()).kt is None
    with pytest.raises(ValueError, match="tangential"):
        a.mixed(Params.reference())


def test_recommended_dt_includes_tangential_time_scale():
    """dt <= pi sqrt(mr / (3.5 kt)) / 50: the tangential spring with the
    effective mass (2/7) mr (the LAMMPS time-step warning uses the same)."""
    p = Params.reference()
    stiff = Params.reference(kt=1000.0, mu=0.5, gamma_t=0.0)
    soft = Params.reference(kt=1.0, mu=0.5, gamma_t=0.0)
    assert soft.recommended_dt(MR) == p.recommended_dt(MR)
    assert stiff.recommended_dt(MR) == pytest.approx(
        math.pi * math.sqrt(MR / 3500.0) / 50, rel=1e-15)


# ================================================================== law
def _tan(kt=40.0, mu=0.5, gt=0.0):
    return law.TangentialCoeffs(kt, mu, gt)


def test_law_sticks_below_and_slides_onto_the_coulomb_limit():
    """f_t = -(kt xi + gamma_t v_t) while |f_t| <= mu load; beyond, f_t = mu load
    along the trial force and xi = -f_t / kt (the spring sits on the limit)."""
    n = np.array([[0.0, 0.0, 1.0]] * 3)
    vt = np.array([[1e-3, 0.0, 0.0]] * 3)
    xi = np.array([[1e-6, 2e-6, 0.0], [1e-4, -1e-4, 0.0], [0.0, 0.0, 0.0]])
    load = np.array([1e-2, 1e-3, -1e-3])                  # clipped at 0
    c = _tan(kt=40.0, mu=0.5, gt=2e-3)
    dt = 1e-5
    r = law.tangential_force(c, n, vt, xi, load, dt)
    xi_adv = xi + vt * dt
    trial = -(40.0 * xi_adv + 2e-3 * vt)
    assert not r.slip[0] and np.allclose(r.force[0], trial[0], rtol=1e-15, atol=0)
    assert np.allclose(r.xi[0], xi_adv[0], rtol=1e-15, atol=0)
    assert r.slip[1]
    assert np.linalg.norm(r.force[1]) == pytest.approx(0.5e-3, rel=1e-14)
    assert np.allclose(r.force[1] / np.linalg.norm(r.force[1]),
                       trial[1] / np.linalg.norm(trial[1]), rtol=1e-14)
    assert np.allclose(r.xi[1], -r.force[1] / 40.0, rtol=1e-15)
    assert np.all(r.force[2] == 0.0) and np.all(r.xi[2] == 0.0)   # no load, no friction
    assert r.energy == pytest.approx(0.5 * 40.0 * np.sum(r.xi ** 2, axis=1), rel=1e-15)


def test_law_projects_xi_into_the_tangent_plane_and_setup_does_not_advance():
    """xi -= (xi.n) n every evaluation; the increment v_t dt only in real steps."""
    n = np.array([[0.6, 0.0, 0.8]])
    xi = np.array([[1e-6, 1e-6, 1e-6]])
    vt = np.array([[0.0, 1e-3, 0.0]])
    c = _tan(mu=1e3)
    r0 = law.tangential_force(c, n, vt, xi, [1.0], 1e-5, update=False)
    proj = xi - (xi @ n.T) * n
    assert np.allclose(r0.xi, proj, rtol=1e-15, atol=1e-22)
    assert abs(r0.xi[0] @ n[0]) < 1e-21
    r1 = law.tangential_force(c, n, vt, xi, [1.0], 1e-5, update=True)
    assert np.allclose(r1.xi - r0.xi, vt * 1e-5, rtol=1e-9, atol=0)
    assert np.array_equal(xi, [[1e-6, 1e-6, 1e-6]])            # input untouched


def test_contact_force_returns_the_coulomb_load_only_when_asked():
    """load = f_hys + kc delta (no viscous term, adhesion cancels); None by default."""
    p = Params.reference(damping=5e-3, adhesion="reversible", fa=5e-7)
    c = law.coeffs(p)
    delta = np.array([1e-6, 2e-5, -1e-9])
    r = law.contact_force(c, delta, 0.1, delta.clip(0), None, A)
    assert r.load is None
    rl = law.contact_force(c, delta, 0.1, delta.clip(0), None, A, want_load=True)
    assert np.array_equal(rl.force, r.force)
    f_hys = p.k1 * delta[:2]                                    # first loading
    assert rl.load[:2] == pytest.approx(f_hys + p.kc * delta[:2], rel=1e-14)
    assert rl.load[2] == 0.0


def test_reference_xi_keys_are_seen_from_the_first_atom():
    """Reference convention: a spring given for key (a, b) is seen from atom a;
    (2, 1): w is the same spring as (1, 2): -w (LAMMPS's transfer_history)."""
    p = Params.reference(kt=40.0, mu=0.5, gamma_t=1e-3)
    x = [[0.0, 0.0, 0.0], [2 * A - 1e-6, 0.0, 0.0]]
    v = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0]]
    eng = ReferenceEngine(x, v, [A, A], [M, M], p, 1e-6, omega=[[0, 0, 1.0], [0, 0, 0]])
    w = np.array([0.0, 2e-7, -1e-7])
    hist = {(1, 2): (1e-6, 0)}
    e1 = eng.evaluate(x, v, hist, omega=[[0, 0, 1.0], [0, 0, 0]], xi={(1, 2): w})
    e2 = eng.evaluate(x, v, hist, omega=[[0, 0, 1.0], [0, 0, 0]], xi={(2, 1): -w})
    assert np.array_equal(e1.forces, e2.forces) and np.array_equal(e1.torques, e2.torques)
    assert set(e1.xi_new) == {(1, 2)}
    e0 = eng.evaluate(x, v, hist, update=False, omega=[[0, 0, 1.0], [0, 0, 0]], xi={(2, 1): -w})
    assert np.array_equal(e0.xi_new[(1, 2)], w)                 # setup: spring kept
    # f_t on atom 1 = -(kt xi + gamma_t v_t): n = -x (from 2 to 1), so the spin
    # adds n x (a w1) = +a w1 y to v_t; the spring advanced by v_t dt
    vt = np.array([0.0, 1e-3 + A * 1.0, 0.0])
    assert np.allclose(e1.xi[0], w + vt * 1e-6, rtol=1e-14, atol=0)
    assert np.allclose(e1.ft[0], -(40.0 * e1.xi[0] + 1e-3 * vt), rtol=1e-12, atol=0)
    assert np.allclose(e1.torques[0], -A * np.cross([-1.0, 0, 0], e1.ft[0]), rtol=1e-14)
    with pytest.raises(ValueError, match="friction"):
        ReferenceEngine(x, v, [A, A], [M, M], Params.reference(), 1e-6).evaluate(
            x, v, hist, xi={(1, 2): w})
    with pytest.raises(ValueError, match="3-d"):
        ReferenceEngine([[0, 0], [1, 0]], [[0, 0], [0, 0]], [A, A], [M, M], p, 1e-6)


def test_tangential_coeffs_table_zeroes_frictionless_rows():
    a = Params.reference(kt=40.0, mu=0.5, gamma_t=1e-3)
    b = Params.reference()
    t = law.tangential_coeffs([a, b], np.array([1, 0, 1]))
    assert list(t.kt) == [0.0, 40.0, 0.0] and list(t.mu) == [0.0, 0.5, 0.0]
    with pytest.raises(ValueError, match="friction"):
        law.tangential_coeffs(b)


# ======================================================== LAMMPS driver
def _write_data(path, x, v, omega, radius, density, types, box):
    n = len(x)
    lines = ["mesocontact friction test", "", f"{n} atoms", f"{int(max(types))} atom types", ""]
    for (lo, hi), ax in zip(box, "xyz"):
        lines.append(f"{_r(lo)} {_r(hi)} {ax}lo {ax}hi")
    lines += ["", "Atoms # sphere", ""]
    for k in range(n):
        lines.append(f"{k + 1} {int(types[k])} {_r(2 * radius[k])} {_r(density[k])} "
                     + " ".join(_r(c) for c in x[k]))
    lines += ["", "Velocities", ""]
    for k in range(n):
        lines.append(f"{k + 1} " + " ".join(_r(c) for c in (*v[k], *omega[k])))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _lammps_commands(data, params, dt, runs, dump, *, every=1, frozen=(), gravity=None,
                     periodic=(False, False, False), skin, newton="on", sort=None,
                     local=None, processors=None):
    cmds = ["units si", "atom_style sphere", "atom_modify map array", "dimension 3",
            "boundary " + " ".join("p" if p else "m" for p in periodic),
            f"newton {newton}", "comm_modify vel yes"]
    if sort is not None:
        cmds.append(f"atom_modify sort {sort}")
    if processors is not None:
        cmds.append(f"processors {processors}")
    cmds += [f"read_data {data}", f"neighbor {_r(skin)} bin",
             "neigh_modify every 1 delay 0 check yes", "pair_style gran/luding"]
    if isinstance(params, Params):
        cmds.append(f"pair_coeff * * {params.pair_coeff()}")
    else:
        for (ti, tj), p in sorted(params.items()):
            cmds.append(f"pair_coeff {ti} {tj} {p.pair_coeff()}")
    cmds += [f"timestep {_r(dt)}", "fix mc_nve all nve/sphere"]
    if gravity is not None:
        g = float(np.linalg.norm(gravity))
        cmds.append(f"fix mc_g all gravity {_r(g)} vector " + " ".join(_r(c / g) for c in gravity))
    if len(frozen):
        cmds += ["group mc_frozen id " + " ".join(str(int(i)) for i in frozen),
                 "fix mc_freeze mc_frozen freeze"]
    cmds += ["compute mc_pe all pe/atom pair",
             f"dump mc_d all custom {every} {dump} id x y z vx vy vz fx fy fz "
             "omegax omegay omegaz tqx tqy tqz c_mc_pe",
             "dump_modify mc_d format float %.17g sort id"]
    if local is not None:
        cmds += ["compute mc_pl all pair/local p1 p2",
                 "compute mc_pp all property/local patom1 patom2",
                 f"dump mc_l all local {every} {local} c_mc_pp[1] c_mc_pp[2] c_mc_pl[1] c_mc_pl[2]",
                 "dump_modify mc_l format float %.17g"]
    cmds.append("thermo 0")
    cmds += [f"run {int(n)}" for n in runs]
    return cmds


class Scene:
    """Initial state shared by LAMMPS and the reference engine (SI units)."""

    def __init__(self, x, v, omega, radius, params, dt, *, types=None, density=None,
                 frozen=(), gravity=None, box=None, periodic=(False, False, False), skin=None):
        self.x, self.v, self.omega = (np.array(a, dtype=float) for a in (x, v, omega))
        self.radius = np.array(radius, dtype=float)
        n = len(self.x)
        self.types = np.ones(n, np.int64) if types is None else np.array(types, np.int64)
        self.density = np.full(n, RHO) if density is None else np.array(density, float)
        self.params = params              # one Params for all type pairs, or {(ti, tj): Params}
        self.dt = float(dt)
        self.frozen = np.array(frozen, np.int64)          # atom IDs
        self.gravity = gravity
        self.periodic = tuple(periodic)
        if box is None:
            lo = (self.x - self.radius[:, None]).min(0) - 4 * self.radius.min()
            hi = (self.x + self.radius[:, None]).max(0) + 4 * self.radius.min()
            box = np.stack([lo, hi], axis=1)
        self.box = np.array(box, float)
        self.skin = 0.1 * float(self.radius.min()) if skin is None else skin

    @property
    def mass(self):
        return 4.0 / 3.0 * math.pi * self.radius ** 3 * self.density

    def lammps(self, tmp_path, runs, *, every=1, newton="on", sort=None, local=False, tag="run"):
        """Run in-process; returns (steps, atoms (S, N, NCOL) by id, rmass, local)."""
        from mesocontact.engines.lammps import open_lammps

        data = str(tmp_path / f"{tag}.data")
        dump = str(tmp_path / f"{tag}.dump")
        loc = str(tmp_path / f"{tag}.local") if local else None
        _write_data(data, self.x, self.v, self.omega, self.radius, self.density, self.types,
                    self.box)
        lmp = open_lammps()
        try:
            lmp.commands_list(_lammps_commands(
                data, self.params, self.dt, runs, dump, every=every, frozen=self.frozen,
                gravity=self.gravity, periodic=self.periodic, skin=self.skin, newton=newton,
                sort=sort, local=loc))
            n = len(self.x)
            ids = np.array(lmp.numpy.extract_atom("id"))[:n]
            rmass = np.array(lmp.numpy.extract_atom("rmass"))[:n][np.argsort(ids)]
        finally:
            lmp.close()
        snaps = _read_dump(dump, NCOL)
        steps = np.array([s for s, _ in snaps])
        atoms = np.stack([a for _, a in snaps])
        locs = [a for _, a in _read_dump(loc, 4)] if local else None
        return steps, atoms, rmass, locs

    def reference(self, rmass=None):
        pbox = None
        if any(self.periodic):
            pbox = [tuple(b) if p else None for b, p in zip(self.box, self.periodic)]
        frozen = np.isin(np.arange(1, len(self.x) + 1), self.frozen)
        return ReferenceEngine(self.x, self.v, self.radius, self.mass if rmass is None else rmass,
                               self.params, self.dt, types=self.types, box=pbox, frozen=frozen,
                               gravity=self.gravity, skin=self.skin, omega=self.omega)


def _run_reference(eng, runs, every=1):
    """LAMMPS-like runs (setup at each), state every ``every`` steps incl. step 0."""
    rows = []

    def snap():
        return np.concatenate([eng.x, eng.v, eng.f, eng.omega, eng.torque], axis=1)

    for k, n in enumerate(runs):
        eng.setup()
        if k == 0:
            rows.append(snap())
        for _ in range(n):
            eng.step()
            if eng.ntimestep % every == 0:
                rows.append(snap())
    return np.stack(rows)


# ============================================================ two grains
def _contact_point_velocity(x, v, w, radius):
    """Tangential velocity of grain 1 relative to grain 2 at the contact point."""
    d = x[0] - x[1]
    n = d / np.linalg.norm(d)
    vr = v[0] - v[1]
    vt = vr - (vr @ n) * n + np.cross(n, radius[0] * w[0] + radius[1] * w[1])
    return vt, vr - (vr @ n) * n, vr @ n, n


def _oblique(p, vn, vt, dt, *, omega=((0, 0, 0), (0, 0, 0))):
    """Two equal grains, relative velocity (vn along x closing, vt along y), contact
    starting a fraction of a step after t = 0."""
    gap = 0.4 * vn * dt
    x = [[-(A + gap / 2), 0.0, 0.0], [A + gap / 2, 0.0, 0.0]]
    v = [[vn / 2, vt / 2, 0.0], [-vn / 2, -vt / 2, 0.0]]
    return Scene(x, v, omega, [A, A], p, dt)


def _impact_summary(atoms):
    """Before/after relative velocities of an impact from per-step states (S, 2, >=13)."""
    x, v, w = atoms[..., 0:3], atoms[..., 3:6], atoms[..., 9:12]
    d = np.linalg.norm(x[:, 0] - x[:, 1], axis=1)
    contact = np.flatnonzero(d < 2 * A)
    k0, k1 = contact[0] - 1, contact[-1] + 1                 # last free, first free state
    assert k1 < len(d), "the grains did not separate"
    out = {}
    for tag, k in (("before", k0), ("after", k1)):
        vc, vrt, vrn, n = _contact_point_velocity(x[k], v[k], w[k], [A, A])
        out[tag] = dict(vc=vc, vt=vrt, vn=vrn, n=n, v=v[k, 0] - v[k, 1])
    kmid = (k0 + k1) // 2
    nm = (x[kmid, 0] - x[kmid, 1]) / d[kmid]
    dv = out["after"]["v"] - out["before"]["v"]
    out["dv_n"] = dv @ nm
    out["dv_t"] = np.linalg.norm(dv - (dv @ nm) * nm)
    out["e_n"] = -out["after"]["vn"] / out["before"]["vn"]
    dvc = out["after"]["vc"] - out["before"]["vc"]
    out["dvc_t"] = np.linalg.norm(dvc - (dvc @ nm) * nm)
    out["ncontact"] = len(contact)
    return out


def _atoms_from_reference(rows):
    """Reference snapshots (S, N, 15: x v f omega torque) in dump column order."""
    out = np.zeros(rows.shape[:2] + (NCOL - 1,))
    out[..., 0:3], out[..., 3:6], out[..., 6:9] = rows[..., 0:3], rows[..., 3:6], rows[..., 6:9]
    out[..., 9:12], out[..., 12:15] = rows[..., 9:12], rows[..., 12:15]
    return out


def _scene_atoms(sc, engine, steps, tmp_path, **kw):
    """Per-atom rows of a scene run for ``steps`` steps in LAMMPS or the reference."""
    if engine == "lammps":
        _, atoms, _, _ = sc.lammps(tmp_path, [steps], **kw)
        return atoms[..., 1:]
    return _atoms_from_reference(_run_reference(sc.reference(), [steps], **kw))


SLIDING = Params(k1=100.0, kp=500.0, kc=0.0, phi_f=0.05, kt=100.0 / 3.5, mu=0.3, gamma_t=0.0)


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_full_sliding_oblique_impact_tangential_impulse_is_mu_times_normal(engine, tmp_path):
    """Coulomb sliding throughout the contact: the tangential impulse is mu times
    the normal one, J_t = mu J_n = mu mr (1 + e_n) v_n. Hence, for the relative
    velocity of the centres, Delta v_t = J_t / mr = mu (1 + e_n) v_n, and for the
    relative tangential velocity of the contact point (translation + rotation,
    I = 0.4 m a^2) Delta v_c = J_t / m_t = (mr / m_t) mu (1 + e_n) v_n = 3.5 mu
    (1 + e_n) v_n for equal solid spheres (m_t = mr / (1 + mr (a_i^2/I_i +
    a_j^2/I_j)) = (2/7) mr). Needs load = f_n: kc = 0, no damping, no adhesion.

    v_t = 5 v_n > 3.5 mu (1 + e_n) v_n (= 2 v_n): the contact point never stops,
    and kt v_c > mu k1 v_n during loading: no stick phase.
    v_n = 0.3 mm/s keeps the rotation of the normal during the contact (~5e-4
    rad) far below mu, so that "normal" and "tangential" are well defined.
    """
    vn = 3e-4
    sc = _oblique(SLIDING, vn, 5 * vn, SLIDING.recommended_dt(MR))
    steps = int(1.6 * math.pi * math.sqrt(MR / SLIDING.k1) / sc.dt) + 5
    atoms = _scene_atoms(sc, engine, steps, tmp_path)
    s = _impact_summary(atoms)
    jn = (1.0 + s["e_n"]) * -s["before"]["vn"]          # (1 + e_n) v_n, e_n measured
    # the law as stated, Delta v_t = mu (1 + e_n) v_n, and for the contact point
    assert s["dv_t"] / jn == pytest.approx(SLIDING.mu, rel=0.02)              # meas. 1e-3
    assert s["dvc_t"] / jn == pytest.approx(3.5 * SLIDING.mu, rel=0.02)       # meas. 1e-3
    # the impulse ratio itself (normal velocity change in the mid-contact frame):
    # round-off and O(dt) start of sliding only, measured 4e-6
    assert s["dv_t"] / s["dv_n"] == pytest.approx(SLIDING.mu, rel=1e-3)
    assert s["dvc_t"] / s["dv_n"] == pytest.approx(3.5 * SLIDING.mu, rel=1e-3)
    # friction leaves the normal restitution of eq. 27 (kc = 0) alone; measured 2e-4
    chi = -s["before"]["vn"] / SLIDING.v_p(MR, A)
    assert s["e_n"] == pytest.approx(theory.restitution(SLIDING.eta, SLIDING.beta, chi),
                                     rel=1e-3)
    # it did slide: the contact point still moves forward after the impact
    assert s["after"]["vc"] @ s["before"]["vc"] > 0.0


def _sticking_params(zeta=0.1, phase=1.25):
    """Elastic normal (kp = k1: a half sine of t_c = pi sqrt(mr/k1)) and a
    tangential oscillator with omega_t t_c = phase pi for m_t = (2/7) mr."""
    k1 = 100.0
    mt = 2.0 / 7.0 * MR
    kt = mt * (phase * math.pi / (math.pi * math.sqrt(MR / k1))) ** 2
    return Params(k1=k1, kp=k1, kc=0.0, phi_f=0.05, kt=kt, mu=100.0,
                  gamma_t=2.0 * zeta * math.sqrt(kt * mt))


def _spring_dashpot_restitution(kt, gamma_t, mt, tc):
    """e_t = -u(t_c)/u(0) of m_t u' = -kt xi - gamma_t u, xi' = u, xi(0) = 0."""
    w0 = math.sqrt(kt / mt)
    z = gamma_t / (2.0 * math.sqrt(kt * mt))
    wd = w0 * math.sqrt(1.0 - z * z)
    return -math.exp(-z * w0 * tc) * (math.cos(wd * tc) - z * w0 / wd * math.sin(wd * tc))


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_sticking_oblique_impact_follows_the_tangential_spring_dashpot(engine, tmp_path):
    """Sticking contact: the contact point's relative tangential velocity u obeys
    a damped oscillator with the effective tangential mass m_t.

    Derivation. A tangential force f_t (on i, -f_t on j, f_t perpendicular to
    n) at the contact point changes the centres' relative velocity by f_t/mr and
    the spins by -a_i n x f_t / I_i, -a_j n x f_t / I_j; the contact-point term
    n x (a_i w_i + a_j w_j) then changes by (a_i^2/I_i + a_j^2/I_j) f_t, since
    n x (n x f_t) = -f_t. So u' = f_t / m_t with 1/m_t = 1/mr + a_i^2/I_i +
    a_j^2/I_j, i.e. m_t = mr / (1 + mr (a_i^2/I_i + a_j^2/I_j)) = (2/7) mr for
    equal solid spheres (I = 0.4 m a^2, mr = m/2: 1 + (m/2)(5/m) = 7/2). While
    sticking xi' = u and f_t = -(kt xi + gamma_t u):
    m_t xi'' + gamma_t xi' + kt xi = 0 with xi(0) = 0, xi'(0) = u0, for the
    duration t_c = pi sqrt(mr / k1) of the (elastic, undamped) normal contact.
    With w0 = sqrt(kt/m_t), zeta = gamma_t / (2 sqrt(kt m_t)), wd = w0 sqrt(1 -
    zeta^2): u(t)/u0 = exp(-zeta w0 t) (cos wd t - zeta w0/wd sin wd t), and
    the tangential restitution is e_t = -u(t_c)/u0.

    Here w0 t_c = 1.25 pi, zeta = 0.1: e_t = 0.440 (with m_t = mr it would be
    0.490, with the rotation of one grain only 0.777). mu = 100 keeps the
    contact stuck (|f_t| <= mu f_n needs mu > kt u0 / (k1 v_n) = 0.89 at the
    start; the Coulomb slip forced by f_n -> 0 at the very end lasts ~1e-4 t_c).
    Initial spins make u0 twice the centres' tangential velocity.
    Tolerance 1% of e_t (O(dt^2) integration, dt = t_c/800; measured 6e-5).
    """
    p = _sticking_params()
    tc = math.pi * math.sqrt(MR / p.k1)
    vn, vt = 1e-3, 1e-3
    w = vt / (2 * A)                       # contact point: u0 = vt + 2 a w = 2 vt
    sc = _oblique(p, vn, vt, tc / 800, omega=((0, 0, w), (0, 0, w)))
    steps = 900
    atoms = _scene_atoms(sc, engine, steps, tmp_path)
    s = _impact_summary(atoms)
    u0, u1 = s["before"]["vc"], s["after"]["vc"]
    assert np.linalg.norm(u0) == pytest.approx(2 * vt, rel=1e-3)
    e_t = -(u1 @ u0) / (u0 @ u0)
    expect = _spring_dashpot_restitution(p.kt, p.gamma_t, 2.0 / 7.0 * MR, tc)
    assert e_t == pytest.approx(expect, rel=0.01)
    assert abs(s["e_n"] - 1.0) < 1e-3                       # elastic normal contact


# ====================================================== rolling / sliding
BIG = 1e4 * A              # a frozen grain this large is locally flat for the small one
KT_INCLINE = 100.0 / 3.5
MT_INCLINE = M / 3.5       # m_t = m / (1 + m a^2 / I) against a frozen partner


def _incline_params(mu, **kw):
    """Rolling/sliding contact: tangential damping zeta = 5 (over-damped), so that
    the start-up transient of the friction force overshoots its steady value by
    0.9% only, and the creep decays on 2 zeta / w_t = 3.3 ms."""
    gamma_t = 2 * 5.0 * math.sqrt(KT_INCLINE * MT_INCLINE)
    base = dict(k1=100.0, kp=500.0, kc=0.0, phi_f=0.05, damping=0.02)
    base.update(kw)
    return Params(**base, kt=KT_INCLINE, mu=mu, gamma_t=gamma_t)


def _incline(p, theta, tmp_path, engine, t_end=0.03):
    """A grain at rest on top of a big frozen grain under gravity tilted by theta
    (its along-slope acceleration from a fit of v_x over the second half of the
    run, and the final contact-point slip velocity over the grain's speed)."""
    fa = p.fa if p.adhesion != "none" else 0.0
    delta0 = (M * G * math.cos(theta) + fa) / p.k1        # at rest on first loading
    x = [[0.0, 0.0, BIG + A - delta0], [0.0, 0.0, 0.0]]
    gravity = G * np.array([math.sin(theta), 0.0, -math.cos(theta)])
    dt = p.recommended_dt(M)
    box = [[-0.05, 0.05], [-0.05, 0.05], [-A, BIG + 3 * A]]
    sc = Scene(x, np.zeros((2, 3)), np.zeros((2, 3)), [A, BIG], p, dt, types=[1, 2],
               frozen=[2], gravity=gravity, box=box, skin=0.1 * A)
    steps = int(t_end / dt)
    every = 10
    atoms = _scene_atoms(sc, engine, steps, tmp_path, every=every)
    assert np.all(atoms[:, 1, 3:6] == 0.0) and np.all(atoms[:, 1, 9:12] == 0.0)  # frozen: no spin
    t = dt * every * np.arange(len(atoms))
    half = t > 0.5 * t[-1]
    acc = np.polyfit(t[half], atoms[half, 0, 3], 1)[0]
    vc, _, _, _ = _contact_point_velocity(atoms[-1, :, 0:3], atoms[-1, :, 3:6],
                                          atoms[-1, :, 9:12], [A, BIG])
    return acc, np.linalg.norm(vc) / np.linalg.norm(atoms[-1, 0, 3:6])


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_grain_rolls_below_tan_theta_7mu_over_2_and_slides_above(engine, tmp_path):
    """Rolling without slipping needs the friction force (2/7) m g sin(theta)
    (I = 0.4 m a^2), available while it is <= mu m g cos(theta), i.e. for
    tan(theta) <= 7 mu / 2; then a = 5/7 g sin(theta). Above, the contact slides
    with f_t = mu m g cos(theta): a = g (sin(theta) - mu cos(theta)).
    Checked at tan(theta) = 0.9 and 1.1 times 7 mu / 2 (the two accelerations
    then differ by 3.6%); tolerance 1%, measured <= 3e-4."""
    mu = 0.2
    p = _incline_params(mu)
    below = math.atan(0.9 * 3.5 * mu)
    acc, slip = _incline(p, below, tmp_path, engine)
    assert acc == pytest.approx(5.0 / 7.0 * G * math.sin(below), rel=0.01)
    assert slip < 1e-3                                        # rolling: contact at rest
    above = math.atan(1.1 * 3.5 * mu)
    acc, slip = _incline(p, above, tmp_path, engine)
    assert acc == pytest.approx(G * (math.sin(above) - mu * math.cos(above)), rel=0.01)
    assert slip > 0.01


@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_adhesion_shifts_the_sliding_threshold_as_the_coulomb_bracket_predicts(engine, tmp_path):
    """With adhesion the Coulomb limit is mu (f_n,contact + kc delta + fa) =
    mu (f_hys + kc delta). At rest on the incline the normal balance is
    f_hys - fa = m g cos(theta), on first loading f_hys = k1 delta, so the
    bracket is B = (m g cos(theta) + fa)(1 + kc/k1). Rolling needs
    (2/7) m g sin(theta) <= mu B; with fa = 0.5 m g, kc = k1, mu = 0.1 the
    threshold is theta_c = 51.65 deg (tan = 1.26, against 7 mu / 2 = 0.35
    without adhesion, 0.70 with kc delta but without fa, 0.55 with fa but
    without kc delta). At a demand (2/7) m g sin(theta) / (mu B) of 0.95 the grain
    rolls (a = 5/7 g sin(theta)); at 1.05 it slides with a = g sin(theta) - mu B / m
    (1.9% more). Tolerance 1% (0.3% for the sliding acceleration, which the
    rolling one would miss by 1.9%); measured <= 3e-4."""
    from scipy.optimize import brentq

    mu, fa = 0.1, 0.5 * M * G
    p = _incline_params(mu, kc=100.0, adhesion="reversible", fa=fa, kca=100.0)

    def bracket(th):
        return (M * G * math.cos(th) + fa) * (1.0 + p.kc / p.k1)

    def demand(th):
        return 2.0 / 7.0 * M * G * math.sin(th) / (mu * bracket(th))

    theta_c = brentq(lambda th: demand(th) - 1.0, 0.01, 1.5)
    assert math.degrees(theta_c) == pytest.approx(51.65, abs=0.01)
    below = brentq(lambda th: demand(th) - 0.95, 0.01, theta_c)
    acc, slip = _incline(p, below, tmp_path, engine)
    assert acc == pytest.approx(5.0 / 7.0 * G * math.sin(below), rel=0.01)
    assert slip < 1e-3
    above = brentq(lambda th: demand(th) - 1.05, theta_c, 1.5)
    acc, slip = _incline(p, above, tmp_path, engine)
    a_slide = G * math.sin(above) - mu * bracket(above) / M
    assert a_slide / (5.0 / 7.0 * G * math.sin(above)) > 1.018
    assert acc == pytest.approx(a_slide, rel=3e-3)
    assert slip > 0.01


# ================================================================ energy
@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_energy_with_the_tangential_spring_is_conserved_to_order_dt2(engine, tmp_path):
    """Elastic normal contact (kp = k1), no damping, stuck (mu = 100): nothing
    dissipates, and ke + rotational ke + pe, with pe = 0.5 k1 delta^2 +
    0.5 kt |xi|^2 (thermo pe / compute pe/atom), is conserved to O(dt^2) by
    velocity Verlet (docs/model.md sec. 7): halving dt divides the largest deviation
    by ~4 (measured 4.0). Checked over the first 80% of the contact (at the very
    end f_n -> 0 forces a short Coulomb slip, which dissipates)."""
    p = _sticking_params(zeta=0.0)
    tc = math.pi * math.sqrt(MR / p.k1)
    devs = []
    for f in (100, 200):
        sc = _oblique(p, 1e-3, 1e-3, tc / f, omega=((0, 0, 0.5), (0, 0, 0.5)))
        steps = int(1.2 * f)
        if engine == "lammps":
            _, atoms, rmass, _ = sc.lammps(tmp_path, [steps], tag=f"e{f}")
            atoms, pe = atoms[..., 1:], atoms[..., -1].sum(axis=1)
        else:
            eng = sc.reference()
            rows, pe = [], []
            eng.setup()
            for _ in range(steps + 1):
                rows.append(np.concatenate([eng.x, eng.v, eng.f, eng.omega, eng.torque], 1))
                pe.append(eng.pe)
                eng.step()
            atoms, pe, rmass = _atoms_from_reference(np.stack(rows)), np.array(pe), sc.mass
        ke = 0.5 * np.sum(rmass * np.sum(atoms[..., 3:6] ** 2, axis=2), axis=1)
        erot = 0.2 * np.sum(rmass * A * A * np.sum(atoms[..., 9:12] ** 2, axis=2), axis=1)
        d = np.linalg.norm(atoms[:, 0, 0:3] - atoms[:, 1, 0:3], axis=1)
        inside = np.flatnonzero(d < 2 * A)
        window = inside[: int(0.8 * len(inside))]
        e = ke + erot + pe
        assert np.max(pe[window]) > 0.1 * e[0]             # the springs hold real energy
        devs.append(np.max(np.abs(e[window] - e[0])) / e[0])
    assert devs[0] < 1e-3
    assert 3.5 < devs[0] / devs[1] < 4.5


# ============================================ packing: LAMMPS vs reference
def _packing_params(frictionless_12=False):
    """crosscheck's two species with adhesion, damping and friction; 1-2 is mixed
    (both engines), or set explicitly without friction."""
    params = packing_params(friction=True)
    if frictionless_12:
        params[1, 2] = Params(k1=120.0, kp=550.0, kc=90.0, phi_f=0.045, damping=4.5e-3,
                              adhesion="reversible", fa=1.5e-4, kca=11.0)
    return params


def _packing(n=40, seed=3, agitation=1.5, shift=0.0, frictionless_12=False):
    """Touching, agitated, spinning grains of two types in a periodic box
    (lattice planes at x = (2 i + 1) a0 + shift)."""
    rng = np.random.default_rng(seed)
    params = _packing_params(frictionless_12)
    a0 = 1.0e-3
    m = int(math.ceil(n ** (1 / 3)))
    sites = np.array([(i, j, k) for i in range(m) for j in range(m) for k in range(m)], float)
    sites = sites[np.sort(rng.permutation(len(sites))[:n])]
    types = np.where(rng.random(n) < 0.35, 2, 1)
    radius = np.where(types == 1, a0 * rng.uniform(0.975, 1.025, n), a0 * rng.uniform(0.9, 0.97, n))
    x = (sites + 0.5) * 2 * a0 + rng.uniform(-0.01, 0.01, (n, 3)) * a0
    vp = params[1, 1].v_p(0.5 * 4 / 3 * math.pi * a0 ** 3 * RHO, a0)
    v = rng.normal(0.0, agitation * vp / math.sqrt(3), (n, 3))
    omega = rng.normal(0.0, agitation * vp / a0, (n, 3))
    mass = 4 / 3 * math.pi * radius ** 3 * RHO
    v -= (mass[:, None] * v).sum(0) / mass.sum()
    mmin = mass.min()
    dt = min(p.recommended_dt(mmin / 2) for p in params.values())
    L = m * 2 * a0
    x[:, 0] = np.mod(x[:, 0] + shift, L)
    return Scene(x, v, omega, radius, params, dt, types=types, box=[[0.0, L]] * 3,
                 periodic=(True, True, True), skin=0.05 * a0)


def _synchronised(sc, atoms, rmass, steps):
    """For each step n -> n+1, the reference evaluates the state LAMMPS's force
    evaluation saw: x_{n+1} (dumped), v and omega at the half step rebuilt as
    fix nve/sphere forms them (bit-identical), the history (dmax, xi) carried by
    the reference itself from its previous synchronised evaluation. Returns per
    step the relative force, torque and per-atom-energy differences and counts."""
    ref = sc.reference(rmass)
    dtf = 0.5 * sc.dt
    dtfm = dtf / rmass
    dtirot = (dtf / 0.4) / (sc.radius * sc.radius * rmass)
    hist, xi = {}, {}
    out = dict(force=[], torque=[], pe_atom=[], pe=[], slip=0, stick=0, beyond=0)
    for k in range(steps):
        s0, s1 = atoms[k], atoms[k + 1]
        vh = s0[:, 4:7] + dtfm[:, None] * s0[:, 7:10]
        wh = s0[:, 10:13] + dtirot[:, None] * s0[:, 13:16]
        ev = ref.evaluate(s1[:, 1:4], vh, hist, update=True, omega=wh, xi=xi)
        fscale = np.max(np.abs(ev.f), initial=0.0)
        tscale = np.max(np.abs(ev.ft), initial=0.0) * sc.radius.max()
        out["force"].append(np.max(np.abs(ev.forces - s1[:, 7:10])) / fscale)
        out["torque"].append(np.max(np.abs(ev.torques - s1[:, 13:16])) / tscale)
        e_atom = 0.5 * (np.bincount(ev.index[:, 0], ev.energy, len(rmass))
                        + np.bincount(ev.index[:, 1], ev.energy, len(rmass)))
        out["pe_atom"].append(np.max(np.abs(e_atom - s1[:, 16])) / np.max(np.abs(e_atom)))
        out["pe"].append(abs(ev.pe - s1[:, 16].sum()) / abs(ev.pe))
        contact = ev.delta > 0
        out["slip"] += int(np.count_nonzero(ev.slip & contact))
        out["stick"] += int(np.count_nonzero(~ev.slip & contact))
        out["beyond"] += int(np.count_nonzero(~contact))      # held by adhesion, xi = 0
        hist, xi = ev.history_new, ev.xi_new
    return {k: np.array(v) if isinstance(v, list) else v for k, v in out.items()}


def _ownership_flips(local):
    """Contacts whose neighbour-list owner (patom1) changed between dumps: each
    one went through fix neigh/history's transfer_history (xi negated). Pairs
    listed by both atoms (newton off, across a periodic boundary) are skipped."""
    flips, before = 0, {}
    for rows in local:
        now = {}
        for a, b, delta in rows[:, :3]:
            if delta > 0:
                now.setdefault((min(a, b), max(a, b)), set()).add(a)
        flips += sum(1 for k, o in now.items()
                     if len(o) == 1 and len(before.get(k, ())) == 1 and before[k] != o)
        before = now
    return flips


@pytest.mark.parametrize("newton, frictionless_12", [("on", False), ("off", False),
                                                     ("on", True)])
def test_packing_with_friction_matches_lammps_every_step(newton, frictionless_12, tmp_path):
    """LAMMPS against the reference engine on an agitated, spinning, sticky
    two-type packing with friction (mixed 1-2 coefficients, pairs sticking and
    sliding, held by adhesion beyond contact, re-neighboured with atom sorting so
    that pairs change owner and their xi is negated by transfer_history):
    synchronised per-atom forces and torques agree to 1e-10 of the largest pair
    force (torque) of the step (round-off: measured 2.5e-13), the per-atom energy,
    which holds 0.5 kt |xi|^2 of every contact, to 1e-10 (measured 3.3e-13).
    Also with the 1-2 pair set explicitly without friction (per-pair friction
    off inside a friction run)."""
    sc = _packing(frictionless_12=frictionless_12)
    steps = 600
    _, atoms, rmass, local = sc.lammps(tmp_path, [steps], sort="1 2e-4", local=True,
                                       newton=newton)
    sync = _synchronised(sc, atoms, rmass, steps)
    assert np.max(sync["force"]) < 1e-10
    assert np.max(sync["torque"]) < 1e-10
    assert np.max(sync["pe_atom"]) < 1e-10
    assert sync["slip"] > 100 and sync["stick"] > 100 and sync["beyond"] > 100
    assert _ownership_flips(local) > 0


def test_setup_and_chunked_runs_do_not_advance_the_spring(tmp_path):
    """docs/model.md sec. 3: xi advances only in real steps; a LAMMPS setup
    (each ``run``, ``run 0``) uses the projected old spring without the increment
    and stores nothing. Two grains collide obliquely (spinning, damped, sticking
    then sliding, held by adhesion after contact) through runs of 23, 0, 0, 31,
    1, 0, 45 and 80 steps; the reference engine does the same runs. The states
    agree to round-off every step (two grains are not chaotic; measured 5e-16;
    the chunked run itself differs from a single run of 180 steps by 4e-7 m/s,
    since damping sees full-step velocities in the setups), and LAMMPS's
    spring, recovered from its force (gamma_t = 0: f_t = -kt xi whether sticking
    or sliding), equals the reference's (measured 1.4e-15 of its largest value)."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3,
               adhesion="reversible", fa=2e-5, kca=10.0, kt=40.0, mu=0.3, gamma_t=0.0)
    dt = p.recommended_dt(MR)
    sc = _oblique(p, 0.05, 0.03, dt, omega=((10.0, -20.0, 30.0), (0.0, 15.0, -5.0)))
    sc.x[:, 0] += np.array([-1, 1]) * 0.5 * (-p.delta_a)         # start outside the range
    runs = [23, 0, 0, 31, 1, 0, 45, 80]
    _, atoms, _, _ = sc.lammps(tmp_path, runs)
    eng = sc.reference()
    rows, xis = [], []
    for k, n in enumerate(runs):
        eng.setup()
        if k == 0:
            rows.append(np.concatenate([eng.x, eng.v, eng.f, eng.omega, eng.torque], 1))
            xis.append(np.zeros(3))
        for _ in range(n):
            eng.step()
            rows.append(np.concatenate([eng.x, eng.v, eng.f, eng.omega, eng.torque], 1))
            xis.append(eng.tangential_history.get((1, 2), np.zeros(3)))
    ref = _atoms_from_reference(np.stack(rows))[..., :15]
    lmp = atoms[..., 1:16]                                  # x v f omega torque
    assert lmp.shape == ref.shape
    scale = np.max(np.abs(lmp), axis=(0, 1))
    assert np.all(np.abs(lmp - ref).max(axis=(0, 1)) <= 1e-12 * scale)
    # LAMMPS's xi from its forces: f_t = f - (f.n) n on atom 1 = -kt xi (id 1 orientation)
    d = lmp[:, 0, 0:3] - lmp[:, 1, 0:3]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    f = lmp[:, 0, 6:9]
    ft = f - np.einsum("ij,ij->i", f, n)[:, None] * n
    xi_lmp = -ft / p.kt
    xi_ref = np.array(xis)
    touching = np.linalg.norm(d, axis=1) < 2 * A
    assert touching.sum() > 50 and (~touching[5:]).sum() > 50
    assert np.max(np.abs(xi_lmp - xi_ref)) <= 1e-12 * np.max(np.abs(xi_ref))
    assert np.all(xi_ref[~touching] == 0.0)          # held by adhesion: the spring is gone


# ======================================================= MPI and newton
def _lmp_subprocess(sc, tmp_path, steps, nproc, newton):
    data = str(tmp_path / "mpi.data")
    _write_data(data, sc.x, sc.v, sc.omega, sc.radius, sc.density, sc.types, sc.box)
    tag = f"np{nproc}_{newton}"
    dump = str(tmp_path / f"{tag}.dump")
    cmds = _lammps_commands(data, sc.params, sc.dt, [steps], dump, every=steps,
                            periodic=sc.periodic, skin=sc.skin, newton=newton,
                            processors="2 1 1" if nproc == 2 else None)
    inp = tmp_path / f"{tag}.in"
    inp.write_text("\n".join(cmds) + "\n")
    cmd = [venv_command("lmp"), "-in", str(inp), "-log", "none", "-nocite", "-screen", "none"]
    if nproc > 1:
        cmd = [venv_command("mpirun"), "-np", str(nproc)] + cmd
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env=child_env())
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    snaps = _read_dump(dump, NCOL)
    assert [s for s, _ in snaps] == [0, steps]
    return snaps[-1][1]


def _assert_runs_agree(sc, runs, base, ref, tol=1e-10):
    """Every run's rows (id, x v f omega torque pe) and the reference's (x v f omega
    torque) agree with ``base`` to ``tol`` of each column's largest value (x by the
    minimum image)."""
    L = sc.box[:, 1] - sc.box[:, 0]

    def diff(a, b):
        d = np.abs(a - b)
        d[:, 0:3] = np.abs(d[:, 0:3] - L * np.rint(d[:, 0:3] / L))
        return d.max(axis=0)

    scale = np.max(np.abs(base[:, 1:]), axis=0)
    for key, rows in runs.items():
        assert np.array_equal(rows[:, 0], base[:, 0])
        rel = diff(rows[:, 1:], base[:, 1:]) / scale
        assert np.all(rel < tol), (key, rel)
    ref_rel = diff(ref[:, :15], base[:, 1:16]) / scale[:15]
    assert np.all(ref_rel < tol), ref_rel


def test_newton_on_off_and_one_or_two_ranks_agree_with_friction(tmp_path):
    """The friction packing (periodic, two types, sticky) after 100 steps with
    newton on/off on 1 and 2 MPI ranks (processors 2 1 1, so that pairs span
    the ranks and grains migrate with their history): positions, velocities,
    spins, forces, torques and per-atom energies agree with each other and with
    the free-running reference engine. Only the summation order differs, and
    its round-off grows chaotically over the run (measured <= 6e-14 relative);
    a wrong ghost torque or history sign would give O(1) differences. The
    lattice planes sit on the rank boundaries (x = 0 and L/2), so that grains
    migrate between the ranks with their contact history."""
    sc = _packing(shift=-1.0e-3)
    steps = 100
    runs = {(npr, nw): _lmp_subprocess(sc, tmp_path, steps, npr, nw)
            for npr in (1, 2) for nw in ("on", "off")}
    base = runs[1, "on"]
    eng = sc.reference()
    ref = _atoms_from_reference(_run_reference(eng, [steps]))[-1]
    _assert_runs_agree(sc, runs, base, ref)
    # the run did cross ranks: grains moved through the x = L/2 plane
    half = 0.5 * (sc.box[0, 0] + sc.box[0, 1])
    assert np.count_nonzero((sc.x[:, 0] < half) != (base[:, 1] < half)) >= 3
