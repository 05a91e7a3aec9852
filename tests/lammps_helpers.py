"""What the LAMMPS tests of pair gran/luding and fix wall/gran/luding share.

Running LAMMPS (in this process through the ``lammps`` module, or ``lmp`` and
``mpirun -np N lmp`` as subprocesses), reading what it wrote (dumps, ``fix
print`` records, ``compute pair/local`` rows), and the scenes several test
modules use:

* generic: sessions, runs, errors, owned atoms, pair/local rows, dumps;
* pair scenes: two grain types of different size, density and coefficients
  (random or lattice packings written as data files, the sheared dense
  packing ``shear_scene``), and the head-on collision of two reference grains
  (``two_grain_input``) with what a restarted input states again;
* wall scenes: the reference grain and law (docs/model.md sec. 9.7), a box
  ``header``, ``grain`` lines and ``fix print`` records.

Nothing here asserts physics: the tests do, each against its own source.
"""

import contextlib
import math
import subprocess

import numpy as np
import pytest
from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

from conftest import (REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_RADIUS, reduce_local,
                      venv_command)
from mesocontact import Params
from mesocontact.engines.lammps import open_lammps
from mesocontact.params import sphere_mass


# ------------------------------------------------------ running LAMMPS, reading it
EPS = np.finfo(float).eps


@contextlib.contextmanager
def lammps_session(log=None):
    lmp = open_lammps(log=log)
    try:
        yield lmp
    finally:
        lmp.close()


def run_in_process(text):
    """Run a LAMMPS input in this process (plugin loaded by the entry point)."""
    lmp = open_lammps()
    try:
        lmp.commands_string(text)
    finally:
        lmp.close()


def run_lammps(args, cwd, nproc=1, timeout=240):
    """``lmp`` (or ``mpirun -np nproc lmp``) as a subprocess; returns stdout."""
    cmd = [venv_command("lmp")] + list(args) + ["-log", "none", "-nocite"]
    if nproc > 1:
        cmd = [venv_command("mpirun"), "-np", str(nproc)] + cmd
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0 and "ERROR" not in out.stdout, out.stdout[-3000:] + out.stderr
    return out.stdout


def extract_pair(lmp, name):
    """``lmp.extract_pair(name)``: LAMMPS's Python module has it from 29 Aug 2024 on;
    with an older LAMMPS the test stops here with a skip that says so (what it
    asserted before this call has passed)."""
    if not hasattr(lmp, "extract_pair"):
        pytest.skip(f"lammps.extract_pair is in LAMMPS's Python module from 29 Aug 2024 on; "
                    f"this is LAMMPS {lmp.version()} (the checks before it passed)")
    return lmp.extract_pair(name)


def atoms(lmp):
    """Owned atoms sorted by ID: dict of id, x, v, f, radius, mass, type (copies).

    (``numpy.extract_atom`` returns owned and ghost atoms: keep the first nlocal.)
    """
    nlocal = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:nlocal].copy()
    order = np.argsort(ids)
    out = {"id": ids[order]}
    for name, key in (("x", "x"), ("v", "v"), ("f", "f"), ("radius", "radius"),
                      ("mass", "rmass"), ("type", "type")):
        out[name] = lmp.numpy.extract_atom(key)[:nlocal].copy()[order]
    return out


def pair_rows(lmp, values="pl", ids="pid"):
    """compute pair/local rows keyed by the atom-ID pair (min, max).

    ``values`` is a ``pair/local`` compute, ``ids`` a ``property/local patom1
    patom2`` compute over the same neighbour pairs (same cutoff rule, same order).
    """
    v = lmp.numpy.extract_compute(values, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    p = lmp.numpy.extract_compute(ids, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    if v is None or p is None:
        return {}
    assert v.shape[0] == p.shape[0]
    return {(int(min(a, b)), int(max(a, b))): row.copy() for (a, b), row in zip(p, v)}


def min_image(d, box):
    return d - box * np.rint(d / box)


def lmp_box(lmp):
    lo, hi = lmp.extract_box()[:2]
    return np.array(lo), np.array(hi) - np.array(lo)


def read_dump_frames(path):
    """{step: array} of a LAMMPS text dump (custom or local), columns as written."""
    frames = {}
    with open(path) as fh:
        blocks = fh.read().split("ITEM: TIMESTEP\n")[1:]
    for blk in blocks:
        ls = blk.splitlines()
        n = int(ls[2])
        start = next(k for k, line in enumerate(ls) if line.startswith(("ITEM: ATOMS",
                                                                        "ITEM: ENTRIES"))) + 1
        frames[int(ls[0])] = np.array([r.split() for r in ls[start:start + n]],
                                      dtype=float).reshape(n, -1)
    return frames


def pairs_by_id(rows):
    """{(min id, max id): remaining columns} of a local dump frame whose first columns are ids."""
    return {(int(min(r[0], r[1])), int(max(r[0], r[1]))): r[2:] for r in rows}


def load_record(*paths):
    """Rows of fix print records, one per step (each run's setup prints its first
    step again: the first occurrence is kept)."""
    rows = np.vstack([np.loadtxt(p, comments="#", ndmin=2) for p in paths])
    _, first = np.unique(rows[:, 0], return_index=True)
    return rows[first]


LOCAL_DUMP = ("write_dump all local {} c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] "
              "modify format float %.17g")


def local_dump(path):
    """{(id1, id2): [delta, dmax, k2, branch]} of a LOCAL_DUMP file."""
    frames = read_dump_frames(path)
    return pairs_by_id(frames[max(frames)])


ATOMS_DUMP = "write_dump all custom {} id x y z vx vy vz modify format float %.17g sort id"


# --------------------------------------------------------------------- pair scenes
# Two grain types of different size, density and coefficients.  The adhesion
# range fa/kca is long (5e-5 m and 2.7e-5 m, 5% and 2% of a radius) so that
# many pairs sit beyond contact on branch 4 (docs/model.md sec. 5) at any time.
TYPE_RADII = (1.0e-3, 1.2e-3)              # m, mean radius per type (+-10 %)


TYPE_DENSITY = (2000.0, 2500.0)            # kg/m^3


def coeffs_line(itype, adhesion):
    """pair_coeff arguments of the two-type scenes (``adhesion`` = jumpin or reversible)."""
    return {1: f"100 500 100 0.05 damping 0.002 adhesion {adhesion} 1e-4 2",
            2: f"150 600 80 0.04 damping 0.001 adhesion {adhesion} 8e-5 3"}[itype]


def type_params(adhesion):
    """The same coefficients as Params, {type: Params} (mixed pairs by Params.mixed)."""
    return {1: Params(100.0, 500.0, 100.0, 0.05, damping=0.002, adhesion=adhesion,
                      fa=1e-4, kca=2.0),
            2: Params(150.0, 600.0, 80.0, 0.04, damping=0.001, adhesion=adhesion,
                      fa=8e-5, kca=3.0)}


def random_packing(n, box, seed, spread=0.1):
    """n non-overlapping spheres in a periodic cube of side ``box`` (rejection sampling).

    Returns positions (n, 3), radii (n,) and types (n,) in {1, 2}; radii are the
    type's mean radius times a uniform factor in [1 - spread, 1 + spread].
    """
    rng = np.random.default_rng(seed)
    types = rng.integers(1, 3, n)
    radius = np.array(TYPE_RADII)[types - 1] * rng.uniform(1 - spread, 1 + spread, n)
    x = np.zeros((n, 3))
    k = 0
    while k < n:
        p = rng.uniform(0.0, box, 3)
        d = x[:k] - p
        d -= box * np.rint(d / box)
        if np.all(np.einsum("ij,ij->i", d, d) > (radius[:k] + radius[k]) ** 2):
            x[k] = p
            k += 1
    return x, radius, types


def lattice_packing(n_side, spacing, seed, radii=TYPE_RADII, spread=0.03, jitter=2e-5):
    """A jittered cubic lattice of grains of both types, overlapping where a_i + a_j > spacing."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n_side) + 0.5) * spacing
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x += rng.uniform(-jitter, jitter, x.shape)
    types = rng.integers(1, 3, len(x))
    radius = np.array(radii)[types - 1] * rng.uniform(1 - spread, 1 + spread, len(x))
    return x, radius, types, n_side * spacing


def write_data(path, x, v, radius, types, box, density=None, omega=None):
    """A LAMMPS data file (atom_style sphere) with velocities; every number exact (repr).

    ``box`` is the side of a cube from 0 or (xlo, xhi, ylo, yhi, zlo, zhi);
    ``density`` per atom or one value (default: TYPE_DENSITY of each type);
    ``omega`` (N, 3) angular velocities (default 0).
    """
    types = np.asarray(types)
    dens = (np.array(TYPE_DENSITY)[types - 1] if density is None
            else np.broadcast_to(np.asarray(density, float), len(x)))
    bounds = (0.0, box) * 3 if np.isscalar(box) else box
    lines = ["mesocontact test scene", "", f"{len(x)} atoms", f"{int(types.max())} atom types",
             ""]
    lines += [f"{float(bounds[2 * k])!r} {float(bounds[2 * k + 1])!r} {a}lo {a}hi"
              for k, a in enumerate("xyz")]
    lines += ["", "Atoms # sphere", ""]
    lines += [f"{k + 1} {int(types[k])} {float(2 * radius[k])!r} {float(dens[k])!r} "
              f"{float(x[k, 0])!r} {float(x[k, 1])!r} {float(x[k, 2])!r} 0 0 0"
              for k in range(len(x))]
    lines += ["", "Velocities", ""]
    w = np.zeros((len(x), 3)) if omega is None else np.asarray(omega, float)
    lines += [f"{k + 1} {float(v[k, 0])!r} {float(v[k, 1])!r} {float(v[k, 2])!r} "
              f"{float(w[k, 0])!r} {float(w[k, 1])!r} {float(w[k, 2])!r}"
              for k in range(len(x))]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def masses(radius, types):
    return 4.0 / 3.0 * np.pi * radius**3 * np.array(TYPE_DENSITY)[types - 1]


PREP_INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary p p p
comm_modify vel yes
read_data data.gas
pair_style gran/luding
pair_coeff 1 1 COEFF1
pair_coeff 2 2 COEFF2
neighbor 1e-4 bin
fix 1 all nve/sphere
fix 2 all deform 1 x final 0 0.016 y final 0 0.016 z final 0 0.016 remap x
timestep 2e-6
run 1500
write_data data.dense nocoeff
"""


# No fix deform here: with "remap x" it moves owned atoms at the end of a step
# but not their ghost images (updated at the next step's forward comm), so
# anything evaluated between steps (dumps, pair/local) would see stale ghosts.
FLOW_INPUT = """\
variable newt index on
variable every index 0
units si
atom_style sphere
atom_modify map array
boundary p p p
newton ${newt}
processors * 1 1
comm_modify vel yes
read_data ${data}
pair_style gran/luding
pair_coeff 1 1 COEFF1
pair_coeff 2 2 COEFF2
neighbor 1e-4 bin
fix 1 all nve/sphere
timestep 2e-6
compute pl all pair/local p1 p2 p3 p4
compute pid all property/local patom1 patom2
thermo 500
if "${every} > 0" then &
  "dump dl all local ${every} pairs.dump c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[4]" &
  "dump da all custom ${every} atoms.dump id xs ys zs"
dump fin all local ${nsteps} final.${tag} c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4]
dump_modify fin format float %.17g
run ${nsteps}
write_dump all custom atoms.${tag} id x y z vx vy vz modify format float %.17g sort id
"""


def with_coeffs(text, adhesion):
    return text.replace("COEFF1", coeffs_line(1, adhesion)).replace(
        "COEFF2", coeffs_line(2, adhesion))


def shear_scene(tmp_path, adhesion="jumpin", n=300, box=0.02, boost=1.5, seed=1):
    """A dense sheared packing, written to tmp_path/data.dense.

    n grains at random (volume fraction 0.29) in a sinusoidal shear flow
    v_x = 0.2 sin(2 pi y / L) m/s plus a uniform drift ``boost`` along x (a
    moving periodic frame: contacts are unchanged, but every grain travels ~30 %
    of the box through the processor boundaries), compressed by fix deform to
    L = 0.016 m (volume fraction 0.57) in a serial LAMMPS run.
    """
    x, radius, types = random_packing(n, box, seed)
    rng = np.random.default_rng(seed + 1)
    v = 0.02 * rng.standard_normal((n, 3))
    v[:, 0] += 0.2 * np.sin(2 * np.pi * x[:, 1] / box) + boost
    write_data(tmp_path / "data.gas", x, v, radius, types, box)
    (tmp_path / "in.prep").write_text(with_coeffs(PREP_INPUT, adhesion))
    run_lammps(["-in", "in.prep"], tmp_path)


NEWTON_RANKS = [("on", 1), ("off", 1), ("on", 2), ("off", 2)]


def run_newton_rank_variants(cwd, inp, data, nsteps, dumping):
    """Run ``inp`` (variables newt, data, nsteps, tag, every) for each (newton, ranks)
    of NEWTON_RANKS, tagged "<newton>.<ranks>", and a one-ulp calibration run
    (newton on, 1 rank, data.ulp) tagged "ulp.1"; the variant ``dumping`` gets
    ``-var every 20``.  Returns {tag: stdout}."""
    outs = {}
    for newt, nproc in NEWTON_RANKS + [("ulp", 1)]:
        extra = ["-var", "every", "20"] if (newt, nproc) == dumping else []
        out = run_lammps(["-in", inp, "-var", "newt", "on" if newt == "ulp" else newt,
                          "-var", "data", "data.ulp" if newt == "ulp" else data,
                          "-var", "nsteps", str(nsteps), "-var", "tag", f"{newt}.{nproc}"]
                         + extra, cwd, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
        outs[f"{newt}.{nproc}"] = out
    return outs


def frozen_floor(width, height, spacing, diameter):
    """Input lines up to the pair style: a box periodic in x and y, 2 types, and a
    square floor of type-2 grains (``spacing`` apart, group ``floor``) at z = 0."""
    return "\n".join([
        "units si", "atom_style sphere", "atom_modify map array", "boundary p p f",
        "comm_modify vel yes", f"region box block 0 {width!r} 0 {width!r} 0 {height!r}",
        "create_box 2 box", f"lattice sc {spacing!r}",
        f"region floor block 0 {width!r} 0 {width!r} 0 {diameter / 2!r} units box",
        "create_atoms 2 region floor", f"set type 2 diameter {diameter!r}",
        "set type 2 density 2000", "group floor type 2", ""])


def copy_scene(dense_scene, adhesion, tmp_path):
    (tmp_path / "data.dense").write_text(dense_scene(adhesion).read_text())


FLOW_HEAD = FLOW_INPUT.split("thermo 500")[0]


def flow_head(adhesion="jumpin", newton="on", data="data.dense"):
    return with_coeffs(FLOW_HEAD, adhesion).replace("${data}", str(data)).replace(
        "${newt}", newton)


# A packing of 1000 sticky, frictional grains on a periodic simple-cubic lattice,
# each overlapping its six neighbours by 0.05 mm (2.3 % of the diameter), with
# random velocities (3 cm/s rms per component) and optionally a uniform drift.
# Lattice planes lie on the periodic boundary and on the mid-planes, i.e. on
# the processor boundaries of 2 or 4 ranks, so that grains keep crossing them
# between neighbour list builds.
LATTICE_COEFF = "100 500 100 0.05 adhesion reversible 5e-7 100 tangential 28 0.5 0"
LATTICE_INPUT = """\
variable procs index "* 1 1"
units si
atom_style sphere
atom_modify map array
boundary p p p
processors ${procs}
comm_modify vel yes
read_data ${data}
pair_style gran/luding
pair_coeff * * COEFF
neighbor 1e-4 bin
fix 1 all nve/sphere
timestep 3e-6
compute pl all pair/local p1 p2 p3 p4 p5 p6 p7 p8 p9 p10
compute pid all property/local patom1 patom2
"""
LATTICE_STATE = ("write_dump all custom {} id x y z vx vy vz omegax omegay omegaz "
                 "modify format float %.17g sort id")


def sticky_lattice(path, drift=(0.0, 0.0, 0.0), n_side=10, spacing=2.15e-3, seed=5,
                   scale=1.0):
    """Write the lattice packing to ``path`` (velocities multiplied by ``scale``, e.g.
    1 + 2^-52 for a one-ulp calibration run); returns the box length (m)."""
    g = np.arange(n_side) * spacing
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    v = 0.03 * np.random.default_rng(seed).standard_normal(x.shape) + np.array(drift)
    write_data(path, x, v * scale, np.full(len(x), 1.1e-3), np.ones(len(x), int),
               n_side * spacing)
    return n_side * spacing


def lattice_input(coeff=LATTICE_COEFF):
    """LATTICE_INPUT with its pair coefficients (``-var data`` and optionally
    ``-var procs`` name the data file and the processor grid)."""
    return LATTICE_INPUT.replace("COEFF", coeff)


# the head-on collision of two reference grains (docs/model.md sec. 9.7)
A_REF, RHO_REF = REFERENCE_RADIUS, REFERENCE_DENSITY


M_REF = sphere_mass(A_REF, RHO_REF)


MR_REF = M_REF / 2.0


REFERENCE = Params.reference()       # eta = 4, beta = 1: sticks for 0.5 <= chi <= 1.1547


def two_grain_input(p, v, dt, gap, record=None, radius=A_REF, density=RHO_REF):
    """Two equal grains approaching head-on along x at relative speed v, the gap
    between their surfaces ``gap``; optionally one line per step (step x1 x2 vx1
    vx2 ke pe dmax) printed to ``record``."""
    reach, v, dt, gap = -p.delta_a, float(v), float(dt), float(gap)
    lines = [
        "units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
        "comm_modify vel yes",
        "region box block -0.01 0.01 -0.005 0.005 -0.005 0.005", "create_box 1 box",
        f"create_atoms 1 single {-radius - gap / 2!r} 0 0 units box",
        f"create_atoms 1 single {radius + gap / 2!r} 0 0 units box",
        f"set type 1 diameter {2 * radius!r}", f"set type 1 density {density!r}",
        f"set atom 1 vx {v / 2!r}", f"set atom 2 vx {-v / 2!r}",
        "pair_style gran/luding", f"pair_coeff * * {p.pair_coeff()}",
        f"neighbor {1e-4 + reach!r} bin", "fix 1 all nve/sphere", f"timestep {dt!r}",
        "compute pl all pair/local p1 p2 p3 p4", "compute pid all property/local patom1 patom2",
    ]
    lines += record_lines(record)
    return "\n".join(lines)


def record_lines(record):
    if record is None:
        return []
    return ["compute dm all reduce max c_pl[2]" + reduce_local(),
            f'fix rec all print 1 "$(step) $(x[1]:%.17g) $(x[2]:%.17g) $(vx[1]:%.17g) '
            f'$(vx[2]:%.17g) $(ke:%.17g) $(pe:%.17g) $(c_dm:%.17g)" file {record} screen no']


def restart_commands(restart, p=None, record=None):
    """What a restarted input states again.  pair_style, pair_coeff (optional: ``p``
    replaces them), timestep and newton come from the restart file; fixes,
    computes and ``comm_modify vel`` do not, nor does the neighbor skin (it
    falls back to the 1 mm default of units si: more neighbours, same physics)."""
    lines = [f"read_restart {restart}", "comm_modify vel yes", "fix 1 all nve/sphere",
             "compute pl all pair/local p1 p2 p3 p4",
             "compute pid all property/local patom1 patom2"]
    if p is not None:
        lines.insert(1, f"pair_coeff * * {p.pair_coeff()}")
    return "\n".join(lines + record_lines(record))


def k2_rule(k1, kp, phi_f, a12, dmax, unloading="linear"):
    """docs/model.md sec. 4 step 2: k2 = k1 + (kp - k1) s, s = d/delta_p or sqrt(d/delta_p),
    d = min(dmax, delta_p), delta_p = kp phi_f a12 / (kp - k1) (eq. 11)."""
    delta_p = kp * phi_f * a12 / (kp - k1)
    s = np.minimum(dmax, delta_p) / delta_p
    return k1 + (kp - k1) * (np.sqrt(s) if unloading == "sqrt" else s)


# --------------------------------------------------------------------- wall scenes
A = REFERENCE_RADIUS                  # 1.1e-3 m


RHO = REFERENCE_DENSITY               # 2000 kg/m^3


M = REFERENCE_MASS                    # 1.115e-5 kg; mr = m against a wall (docs/model.md sec. 11)


K1, KP, KC, PHI_F = 100.0, 500.0, 100.0, 0.05


ETA, BETA = (KP - K1) / K1, KC / K1  # 4, 1 (eq. 25)


LAW = "100 500 100 0.05"              # the reference coefficient words


G = 9.81


TC_KP = math.pi * math.sqrt(M / KP)   # half period on the kp branch against a wall: 4.69e-4 s


FIX = "fix wall/gran/luding"


def v_p(a12, m=M):
    """Plastic limit velocity, eqs. 11-13: sqrt(k1/mr) * kp/(kp-k1) * phi_f * a12."""
    return math.sqrt(K1 / m) * KP / (KP - K1) * PHI_F * a12


def header(box, ntypes=1, boundary="f f f"):
    """units si, atom_style sphere, a box (xlo xhi ylo yhi zlo zhi)."""
    b = " ".join(repr(float(c)) for c in box)
    return "\n".join(["units si", "atom_style sphere", "atom_modify map array",
                      f"boundary {boundary}", "comm_modify vel yes",
                      f"region box block {b}", f"create_box {ntypes} box", ""])


def grain(k, x, v=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), a=A, rho=RHO, itype=1):
    """create_atoms + set lines for atom k (IDs assigned in creation order)."""
    x, v, w = ([repr(float(c)) for c in t] for t in (x, v, omega))
    return "\n".join([f"create_atoms {itype} single {' '.join(x)} units box",
                      f"set atom {k} diameter {2 * a!r}", f"set atom {k} density {rho!r}",
                      f"set atom {k} vx {v[0]} vy {v[1]} vz {v[2]}",
                      f"set atom {k} omega {' '.join(w)}", ""])


def record(path, *quantities, every=1):
    """fix print of step and the given equal-style expressions at full precision."""
    cols = " ".join(f"$({q}:%.17g)" for q in quantities)
    return f'fix rec all print {every} "$(step) {cols}" file {path} screen no\n'


def load(path):
    return np.loadtxt(path, comments="#", ndmin=2)


def dump_state(path, cols="id x y z vx vy vz omegax omegay omegaz"):
    return f"write_dump all custom {path} {cols} modify format float %.17g sort id\n"


def read_state(path):
    return np.loadtxt(path, skiprows=9, ndmin=2)


# the position, velocity and spin of grain 1, for record()
SPIN_STATE = ("x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]",
              "c_spin[1]", "c_spin[2]", "c_spin[3]")


def run_track(text, path, quantities, steps, runs=1):
    """Record ``quantities`` every step to ``path`` while running ``text`` for
    ``steps`` steps, split into ``runs`` equal runs, in this process; returns the
    rows (step first), one per step (each run's setup prints its first step
    again: the first occurrence is kept)."""
    run_in_process(text + record(path, *quantities) + f"run {steps // runs}\n" * runs)
    r = load(path)
    _, first = np.unique(r[:, 0], return_index=True)
    return r[first]


# the spin of a single grain as equal-style values c_spin[1..3]
SPIN = ("compute omega all property/atom omegax omegay omegaz\n"
        "compute spin all reduce sum c_omega[1] c_omega[2] c_omega[3]\n")


# ------------------------------------------------------------------- input errors
ERROR_BOX = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01)) + grain(1, (0.0, 0.0, 0.0))


def lammps_error(commands, preamble=ERROR_BOX):
    """The message of the LAMMPS error the commands raise (in process): its first
    line only (LAMMPS appends the offending input line, which names everything)."""
    lmp = open_lammps()
    try:
        lmp.commands_string(preamble)
        with pytest.raises(Exception) as err:
            lmp.commands_string(commands)
        message = str(err.value).split("\n")[0]
        assert message.startswith("ERROR"), message
        return message
    finally:
        lmp.close()
