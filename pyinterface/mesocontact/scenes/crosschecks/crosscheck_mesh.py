"""``mesocontact crosscheck --scene mesh``: a triangle-mesh wall in LAMMPS against the
reference engine's (:mod:`mesocontact.engines.mesh_walls`), step by step.

The scene: a drum (radius 8 a, 32 facets, two lifters, closed ends; 100
triangles) turning about y, with sticky grains thrown around inside it: faces,
the concave corners between the wall, the ends and the lifters, the lifters'
convex edges and corners.  The grains do not interact with each other (no
pair style), so every force on them is the mesh's (and gravity).  The law has
damping, reversible adhesion, friction, rolling and twisting resistance.

LAMMPS dumps at every step the positions, velocities, spins, forces and
torques of the grains and prints the fix's global vector.  The reference
evaluates, for each step, the state LAMMPS's force evaluation saw (positions
at the step, velocities and spins half a step back: ``v - dt/2 f/m``,
``w - dt/2 t/I``) with its own history, and the two are compared: the force
and torque of the mesh on each grain over the step's largest force (and
largest torque, ``a`` times the largest force for an arm), and the global
vector (force and torque on the drum, contacts).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import asdict, dataclass

import numpy as np

from ...engines.lammps import open_lammps
from ...engines.mesh_walls import MeshWall, MeshWallEngine
from ...engines.threads import SERIAL, thread_count
from ...meshes import drum, write_stl
from ...params import Params, sphere_mass

__all__ = ["MeshCheck", "mesh_crosscheck", "format_mesh_report"]

RADIUS, DENSITY = 1.1e-3, 2000.0
G = 9.81


@dataclass
class MeshCheck:
    """The comparison (maxima over steps 1..S)."""

    steps: int
    grains: int
    triangles: int
    max_force_rel: float
    max_torque_rel: float
    max_vector_rel: float
    contact_count_mismatch: int
    contact_steps: int
    most_contacts: int
    tol: float

    @property
    def passed(self) -> bool:
        return (self.max_force_rel <= self.tol and self.max_torque_rel <= self.tol
                and self.max_vector_rel <= self.tol and self.contact_count_mismatch == 0
                and self.contact_steps > 0)

    def to_dict(self):
        return dict(asdict(self), passed=self.passed)


def _params():
    return Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3,
                  adhesion="reversible", fa=5e-7, kca=100.0, kt=28.0, mu=0.5, gamma_t=0.01,
                  kr=28.0, mu_r=0.1, gamma_r=1e-4, ko=28.0, mu_o=0.1, gamma_o=1e-4)


def _grains(n, seed):
    """n grains at random inside the drum (radius 8 a, y from 0 to 6 a), away from
    the walls, thrown at up to 0.3 m/s and spinning."""
    rng = np.random.default_rng(seed)
    x = []
    while len(x) < n:
        r, phi = 5.5 * RADIUS * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        x.append((r * np.cos(phi), rng.uniform(1.2, 4.8) * RADIUS, r * np.sin(phi)))
    return np.array(x), rng.normal(0.0, 0.15, (n, 3)), rng.normal(0.0, 50.0, (n, 3))


def _lammps(path_stl, wall, p, x, v, w, steps, dt, workdir, threads):
    """Run the scene on ``threads`` OpenMP threads; returns per-step arrays
    (steps + 1, N, 15) and vectors (steps + 1, 7)."""
    dump = os.path.join(workdir, "mesh.dump")
    vec = os.path.join(workdir, "mesh.vector")
    lines = ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
             "comm_modify vel yes", "region box block -0.012 0.012 -0.002 0.009 -0.012 0.012",
             "create_box 1 box"]
    for k in range(len(x)):
        lines += [f"create_atoms 1 single {' '.join(repr(float(c)) for c in x[k])} units box",
                  f"set atom {k + 1} diameter {2 * RADIUS!r} density {DENSITY!r}",
                  f"set atom {k + 1} vx {float(v[k, 0])!r} vy {float(v[k, 1])!r} "
                  f"vz {float(v[k, 2])!r}",
                  f"set atom {k + 1} omega {' '.join(repr(float(c)) for c in w[k])}"]
    lines += ["fix 1 all nve/sphere", f"fix g all gravity {G!r} vector 0 0 -1",
              f"fix w all wall/gran/luding {p.pair_coeff()} mesh {path_stl} "
              f"{wall.lammps_motion()}",
              f"timestep {dt!r}", "thermo_modify norm no",
              f"dump d all custom 1 {dump} id x y z vx vy vz omegax omegay omegaz fx fy fz "
              "tqx tqy tqz",
              "dump_modify d format float %.17g sort id",
              'fix pr all print 1 "$(step) ' + " ".join(f"$(f_w[{k}]:%.17g)"
                                                       for k in range(1, 8))
              + f'" file {vec} screen no',
              f"run {steps}"]
    lmp = open_lammps(threads=threads)
    try:
        lmp.commands_string("\n".join(lines))
    finally:
        lmp.close()
    frames = {}
    with open(dump) as fh:
        blocks = fh.read().split("ITEM: TIMESTEP\n")[1:]
    for blk in blocks:
        ls = blk.splitlines()
        n = int(ls[2])
        frames[int(ls[0])] = np.array([r.split() for r in ls[8:8 + n]], float)[:, 1:]
    rows = np.loadtxt(vec, comments="#", ndmin=2)
    _, first = np.unique(rows[:, 0], return_index=True)
    vector = rows[first][:, 1:]
    return np.array([frames[s] for s in range(steps + 1)]), vector


def mesh_crosscheck(n=12, steps=2000, seed=1, tol=1e-12, keep=None,
                    threads=SERIAL) -> MeshCheck:
    """Run the drum scene in LAMMPS and compare the reference step by step.

    Parameters
    ----------
    n : int
        Grains.
    steps : int
    seed : int
        Initial positions, velocities and spins.
    tol : float
        Largest relative difference that passes.
    keep : str, optional
        Directory for the STL file and LAMMPS's dumps (else a temporary one).
    threads : int
        OpenMP threads of the LAMMPS run (default 1).  Each grain's mesh
        force is the serial one on any thread count; only the sums over
        grains (the drum's force and torque) are added in another order.
    """
    threads = thread_count(threads)
    p = _params()
    m = sphere_mass(RADIUS, DENSITY)
    dt = p.recommended_dt(m)
    tris = drum(8 * RADIUS, 6 * RADIUS, 32, lifters=2, lifter_height=2 * RADIUS,
                lifter_width=1.5 * RADIUS)
    wall = MeshWall(tris, p, motion="rotate", pivot=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0),
                    period=0.05)
    x, v, w = _grains(n, seed)
    with tempfile.TemporaryDirectory() as tmp:
        work = keep or tmp
        os.makedirs(work, exist_ok=True)
        stl = os.path.join(work, "drum.stl")
        write_stl(stl, tris)
        state, vector = _lammps(stl, wall, p, x, v, w, steps, dt, work, threads)
    engine = MeshWallEngine(wall, n)
    radius = np.full(n, RADIUS)
    inertia = 0.4 * m * RADIUS**2
    gravity = np.array([0.0, 0.0, -m * G])
    worst = dict(force=0.0, torque=0.0, vector=0.0)
    mismatch = contact_steps = most = 0
    for s in range(steps + 1):
        fr = state[s]
        xs, vs, ws, fs, ts = fr[:, 0:3], fr[:, 3:6], fr[:, 6:9], fr[:, 9:12], fr[:, 12:15]
        # the state the force evaluation saw: velocities half a step back (not at setup)
        vh = vs - 0.5 * dt * fs / m if s > 0 else vs
        wh = ws - 0.5 * dt * ts / inertia if s > 0 else ws
        ev = engine.evaluate(xs, vh, wh, radius, dt, s, update=s > 0)
        fw = fs - gravity
        fscale = max(float(np.abs(fw).max()), 1e-300)
        tscale = RADIUS * fscale
        worst["force"] = max(worst["force"], float(np.abs(fw - ev.F).max()) / fscale)
        worst["torque"] = max(worst["torque"], float(np.abs(ts - ev.T).max()) / tscale)
        lv = vector[s]
        dv = max(float(np.abs(lv[0:3] - ev.force).max()) / fscale,
                 float(np.abs(lv[3:6] - ev.torque).max()) / (8 * tscale))
        worst["vector"] = max(worst["vector"], dv)
        mismatch += int(lv[6] != ev.ncontact)
        contact_steps += int(ev.ncontact > 0)
        most = max(most, ev.ncontact)
    return MeshCheck(steps, n, len(engine.geometry.tri), worst["force"], worst["torque"],
                     worst["vector"], mismatch, contact_steps, most, tol)


def format_mesh_report(c: MeshCheck) -> str:
    return "\n".join([
        f"crosscheck --scene mesh: {c.grains} grains in a turning drum of {c.triangles} "
        f"triangles, {c.steps} steps",
        f"  mesh force on each grain: max |dF|/Fmax = {c.max_force_rel:.3e}",
        f"  mesh torque on each grain: max |dT|/(a Fmax) = {c.max_torque_rel:.3e}",
        f"  force and torque on the drum, f_w[1..6]: {c.max_vector_rel:.3e}",
        f"  contacts f_w[7] differing in {c.contact_count_mismatch} steps; steps with "
        f"contacts {c.contact_steps}, at most {c.most_contacts} at once",
        f"{'PASSED' if c.passed else 'FAILED'} (tol {c.tol:g})",
        f"max relative force difference: {max(c.max_force_rel, c.max_torque_rel):.3e}",
    ])
