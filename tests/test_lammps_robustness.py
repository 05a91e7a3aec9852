"""pair_style gran/luding under the conditions of real simulations: MPI ranks and newton,
restarts and data files, type mixing, unequal and frozen grains, fix pour, energy.

Each test runs LAMMPS (in process through the ``lammps`` module, or ``lmp`` and
``mpirun -np 2`` as subprocesses) and checks its numbers against a source that
does not share code with the C++ style: closed forms written out here, the
NumPy reference engine (``mesocontact.engines.reference``), brute-force pair searches,
or conservation laws.  Equations are those of docs/model.md (cited as
"docs/model.md sec. N") and of the paper (Singh, Magnanimo & Luding 2014, "eq. N").

1. invariance: newton on/off and 1 vs 2 MPI ranks agree to round-off while
   grains and their (beyond-contact, jump-in) contacts migrate between ranks;
2. restart: write_restart/read_restart continues exactly, keeps coefficients,
   mixing, cutoff and every contact's history; pair_coeff after read_restart
   wins; write_data/read_data keep every pair_coeff line;
3. mixtures: the mixing rule of interfaces.md, eqs. 27/28 for unequal radii
   and densities and for a frozen substrate, complete neighbour lists under
   ``fix pour`` with polydisperse grains;
4. diagnostics: ``compute pair/local p1 p2 p3 p4`` and ``thermo pe`` on a
   running packing against geometry and the NumPy law (docs/model.md secs. 4, 7);
5. energy: ke + pe conserved to O(dt^2) without dissipation, never rising
   beyond the O(dt^2) Verlet fluctuation with it (docs/model.md sec. 7);
6. a "force-style yaml test": forces, pair virial and energy of a small mixed
   packing against the reference engine, newton on and off, and after restart.

Scenes are generated in each test's tmp dir (data files written from Python or
by one serial LAMMPS run, so every variant reads the same atoms with the same
IDs).  Two xfail(strict) tests document restart bugs found here (history fix ID
tied to the pair's instance number; the write_restart command corrupting the
history of contacts through ghost atoms); the other restart tests use fresh
``lmp`` processes and ``run 0 post no`` before write_restart, which avoid them.
"""

import contextlib
import math
import re
import subprocess
import time

import numpy as np
import pytest
from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

from conftest import REFERENCE_DENSITY, REFERENCE_RADIUS, closed_form_en, venv_command
from mesocontact import Params, impact, law
from mesocontact.engines.lammps import open_lammps
from mesocontact.params import sphere_mass
from mesocontact.engines.reference import ReferenceEngine

EPS = np.finfo(float).eps

# --------------------------------------------------------------------- scenes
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


def write_data(path, x, v, radius, types, box):
    """A LAMMPS data file (atom_style sphere) with velocities; every number exact (repr)."""
    dens = np.array(TYPE_DENSITY)[types - 1]
    lines = ["mesocontact robustness scene", "", f"{len(x)} atoms", "2 atom types", ""]
    lines += [f"0 {float(box)!r} {a}lo {a}hi" for a in "xyz"]
    lines += ["", "Atoms # sphere", ""]
    lines += [f"{k + 1} {int(types[k])} {float(2 * radius[k])!r} {float(dens[k])!r} "
              f"{float(x[k, 0])!r} {float(x[k, 1])!r} {float(x[k, 2])!r} 0 0 0"
              for k in range(len(x))]
    lines += ["", "Velocities", ""]
    lines += [f"{k + 1} {float(v[k, 0])!r} {float(v[k, 1])!r} {float(v[k, 2])!r} 0 0 0"
              for k in range(len(x))]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def masses(radius, types):
    return 4.0 / 3.0 * np.pi * radius**3 * np.array(TYPE_DENSITY)[types - 1]


# ------------------------------------------------------------ LAMMPS helpers
@contextlib.contextmanager
def lammps_session(log=None):
    lmp = open_lammps(log=log)
    try:
        yield lmp
    finally:
        lmp.close()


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


def run_lammps(args, cwd, nproc=1, timeout=240):
    """``lmp`` (or ``mpirun -np nproc lmp``) as a subprocess; returns stdout."""
    cmd = [venv_command("lmp")] + list(args) + ["-log", "none", "-nocite"]
    if nproc > 1:
        cmd = [venv_command("mpirun"), "-np", str(nproc)] + cmd
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0 and "ERROR" not in out.stdout, out.stdout[-3000:] + out.stderr
    return out.stdout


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


# ============================================================ 1. invariance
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


@pytest.fixture(scope="module")
def dense_scene(tmp_path_factory):
    """{adhesion mode: path of data.dense}, each prepared once per module."""
    made = {}

    def get(adhesion):
        if adhesion not in made:
            d = tmp_path_factory.mktemp(f"dense_{adhesion}")
            shear_scene(d, adhesion)
            made[adhesion] = d / "data.dense"
        return made[adhesion]
    return get


def copy_scene(dense_scene, adhesion, tmp_path):
    (tmp_path / "data.dense").write_text(dense_scene(adhesion).read_text())


def migration_statistics(tmp_path):
    """Contacts whose grains changed side of the processor boundary (x_s = 0.5 or the
    periodic edge, ``processors 2 1 1``) between dump frames while the contact
    persisted, counted for all contacts and for beyond-contact (branch 4) ones."""
    pairs = read_dump_frames(tmp_path / "pairs.dump")
    grains = read_dump_frames(tmp_path / "atoms.dump")
    steps = sorted(pairs)
    moved = moved4 = kept4 = 0
    for s0, s1 in zip(steps[:-1], steps[1:]):
        side = [dict(zip(grains[s][:, 0].astype(int), np.mod(grains[s][:, 1], 1.0) >= 0.5))
                for s in (s0, s1)]
        p0, p1 = ({k: r[2] for k, r in pairs_by_id(pairs[s]).items() if r[2] > 0}
                  for s in (s0, s1))
        for key in p0.keys() & p1.keys():
            crossed = any(side[0][a] != side[1][a] for a in key)
            moved += crossed
            if p0[key] == 4 and p1[key] == 4:
                kept4 += 1
                moved4 += crossed
    return moved, moved4, kept4


@pytest.mark.mpi
def test_newton_and_mpi_ranks_agree_to_roundoff_while_contacts_migrate(tmp_path, dense_scene):
    """Newton's third law applied on one side (newton on) or on both (newton off),
    and one or two MPI ranks, are the same sums in a different order: the runs
    must agree to round-off (docs/model.md sec. 3: dmax and touched are handed over
    unchanged when a contact moves between ranks or is re-neighboured).

    Scene: 300 grains of two types, jump-in adhesion with a long range (pairs
    held beyond contact only by their ``touched`` history), damping, plasticity,
    compressed beforehand (serial run, write_data) to a volume fraction of 0.57
    and sheared, with a drift that carries every grain through the processor
    boundaries (``processors * 1 1``).  2000 steps.

    Tolerance: the differences are seeded by round-off (~1 ulp of a force per
    step) and grow by the chaotic dynamics of a granular packing.  The test
    calibrates that growth with a fifth run whose initial velocities differ by
    one ulp (factor 1 + 2^-52), and allows 100 times its divergence.  A wrong
    hand-over of one contact's history (say touched lost for one step) changes
    a velocity by ~fa dt / m = 1e-4 N * 2e-6 s / 8e-6 kg = 2.5e-5 m/s, six
    orders of magnitude above what this allows (~3e-11 m/s)."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    # the one-ulp calibration run starts from velocities scaled by 1 + 2^-52
    text = (tmp_path / "data.dense").read_text()
    head, vel = text.split("\nVelocities\n\n")
    rows = []
    for line in vel.strip().splitlines():
        p = line.split()
        rows.append(" ".join([p[0]] + [repr(float(t) * (1.0 + 2.0**-52)) for t in p[1:4]]
                             + p[4:]))
    (tmp_path / "data.ulp").write_text(head + "\nVelocities\n\n" + "\n".join(rows) + "\n")
    (tmp_path / "in.flow").write_text(with_coeffs(FLOW_INPUT, "jumpin"))

    variants = [("on", 1), ("off", 1), ("on", 2), ("off", 2)]
    builds = []
    t0 = time.perf_counter()
    for newt, nproc in variants + [("ulp", 1)]:
        data = "data.ulp" if newt == "ulp" else "data.dense"
        extra = ["-var", "every", "20"] if (newt, nproc) == ("on", 1) else []
        out = run_lammps(["-in", "in.flow", "-var", "newt", "on" if newt == "ulp" else newt,
                          "-var", "data", data, "-var", "nsteps", "2000",
                          "-var", "tag", f"{newt}.{nproc}"] + extra, tmp_path, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
        builds.append(int(re.search(r"Neighbor list builds = (\d+)", out).group(1)))
    elapsed = time.perf_counter() - t0

    def state(tag):
        a = np.loadtxt(tmp_path / f"atoms.{tag}", skiprows=9)
        final = read_dump_frames(tmp_path / f"final.{tag}")
        return a, pairs_by_id(final[max(final)])

    box = 0.016
    ref_atoms, ref_pairs = state("on.1")
    ulp_atoms, _ = state("ulp.1")
    vmax = np.abs(ref_atoms[:, 4:7]).max()
    dx_ulp = np.abs(min_image(ulp_atoms[:, 1:4] - ref_atoms[:, 1:4], box)).max()
    dv_ulp = np.abs(ulp_atoms[:, 4:7] - ref_atoms[:, 4:7]).max()
    tol_x = 100.0 * max(dx_ulp, EPS * box)
    tol_v = 100.0 * max(dv_ulp, EPS * vmax)
    print(f"\n1-ulp calibration: dx {dx_ulp:.3g} m, dv {dv_ulp:.3g} m/s (v max {vmax:.3g});"
          f" 5 runs in {elapsed:.1f} s")
    in_range = {k: r for k, r in ref_pairs.items() if r[3] > 0}
    for newt, nproc in variants[1:]:
        a, pairs = state(f"{newt}.{nproc}")
        assert np.array_equal(a[:, 0], ref_atoms[:, 0])
        dx = np.abs(min_image(a[:, 1:4] - ref_atoms[:, 1:4], box)).max()
        dv = np.abs(a[:, 4:7] - ref_atoms[:, 4:7]).max()
        # the same contacts, with the same history overlap (dmax) and branch
        other = {k: r for k, r in pairs.items() if r[3] > 0}
        assert other.keys() == in_range.keys()
        ddmax = max(abs(other[k][1] - r[1]) for k, r in in_range.items())
        branches_differ = sum(other[k][3] != r[3] and {other[k][3], r[3]} != {2, 3}
                              for k, r in in_range.items())
        print(f"newton {newt}, {nproc} rank(s) vs newton on, 1 rank: dx {dx:.3g} m, "
              f"dv {dv:.3g} m/s, d(dmax) {ddmax:.3g} m over {len(in_range)} contacts")
        assert dx <= tol_x and dv <= tol_v, (dx, tol_x, dv, tol_v)
        assert ddmax <= tol_x
        assert branches_differ == 0

    # the scene does what the test claims: contacts cross the processor boundary,
    # among them pairs held beyond contact by jump-in adhesion alone
    moved, moved4, kept4 = migration_statistics(tmp_path)
    n4 = sum(r[3] == 4 for r in in_range.values())
    print(f"contacts carried across the processor boundary: {moved}; of them beyond "
          f"contact (branch 4): {moved4}; branch-4 pairs kept between frames: {kept4}; "
          f"branch 4 at the end: {n4}; neighbour list builds per run: {builds}")
    assert moved >= 100 and moved4 >= 5 and kept4 >= 500 and min(builds) >= 100


# ============================================================== 2. restart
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
    return ["compute dm all reduce max c_pl[2] inputs local",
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


def test_restart_continues_a_sticking_pair_exactly_on_the_tensile_and_k2_branches(tmp_path):
    """Two reference grains (eta = 4, beta = 1, no damping) hit at chi = 0.8, inside
    the sticking window [chi_c1, chi_c2] = [0.5, 1.1547] (eqs. 31, 35): they
    stick, unload onto the tensile branch -kc delta (dmax lowered every step,
    docs/model.md sec. 4 step 4), then oscillate on a k2 line that touches the
    tensile branch once per period.  write_restart at step 400 (mid tensile
    phase), read_restart in a new ``lmp`` process, run 600 more steps.

    Expected: bit-identical to the uninterrupted run split at step 400 (the
    restart holds x, v and the history exactly; tolerance 1e-10 relative,
    while the measured difference is 0), and, since there is
    no damping, within round-off of one single 1000-step run (the setup at the
    split re-evaluates the force from the same x and dmax: ~1 ulp).  The
    per-contact history read back by compute pair/local (delta, dmax, k2,
    branch) after read_restart equals the one before write_restart exactly."""
    p = REFERENCE
    tc = p.contact_time(MR_REF, "kp")
    dt = tc / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    scene = two_grain_input(p, v, dt, 0.37 * v * dt, record="{}")
    (tmp_path / "in.single").write_text(scene.format("single.txt") + "\nrun 1000\n")
    (tmp_path / "in.write").write_text("\n".join([
        scene.format("split.txt"), "run 400", LOCAL_DUMP.format("before.dump"),
        "write_restart pair.restart", "run 600", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("pair.restart", record="restarted.txt"), "run 0",
        LOCAL_DUMP.format("after.dump"), "run 600", ""]))
    t0 = time.perf_counter()
    for name in ("single", "write", "read"):
        run_lammps(["-in", f"in.{name}"], tmp_path)
    elapsed = time.perf_counter() - t0

    single = load_record(tmp_path / "single.txt")
    split = load_record(tmp_path / "split.txt")
    restarted = np.vstack([split[:401], load_record(tmp_path / "restarted.txt")[1:]])
    assert split.shape == restarted.shape == single.shape == (1001, 8)
    scale = np.array([A_REF, A_REF, v, v])
    d_restart = np.abs((restarted - split)[:, 1:5] / scale).max()
    d_single = np.abs((single - split)[:, 1:5] / scale).max()

    # the continued part visits both branches: dmax falls on the tensile branch only
    dmax = restarted[:, 7]
    falls = np.flatnonzero(np.diff(dmax) < 0) + 1
    after_restart = falls[falls > 400]
    steady = np.count_nonzero(np.diff(dmax[400:]) == 0)
    before, after = local_dump(tmp_path / "before.dump"), local_dump(tmp_path / "after.dump")
    print(f"\nrestart vs split: {d_restart:.3g}; single run vs split: {d_single:.3g} "
          f"(relative to a, v); tensile steps after the restart: {after_restart.size} "
          f"(last at step {after_restart.max()}), k2 steps: {steady}; {elapsed:.1f} s\n"
          f"before write_restart: {before}\nafter read_restart:  {after}")
    # (later touches of the tensile line, once per period, are round-off events)
    assert after_restart.size >= 20 and steady >= 300
    assert d_restart <= 1e-10
    assert d_single <= 1e-10
    assert before.keys() == after.keys() == {(1, 2)}
    assert np.array_equal(before[(1, 2)], after[(1, 2)])
    assert before[(1, 2)][3] in (2, 3) and before[(1, 2)][1] < p.delta_p(A_REF)


def test_restart_read_by_a_second_lammps_instance_keeps_the_contact_history(tmp_path):
    """interfaces.md: the history survives write_restart / read_restart ("stable fix
    IDs").  A Python workflow writes the restart in one lammps() instance and reads
    it in the next one, in the same process; the history overlap of the stuck
    pair (docs/model.md sec. 3) must come back (compute pair/local p2 after
    read_restart equals p2 before write_restart, exactly)."""
    p = REFERENCE
    dt = p.contact_time(MR_REF, "kp") / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    with lammps_session() as lmp:
        lmp.commands_string(two_grain_input(p, v, dt, 0.37 * v * dt))
        lmp.command("run 400")
        before = pair_rows(lmp)
        lmp.command(f"write_restart {tmp_path / 'pair.restart'}")
    with lammps_session() as lmp:
        lmp.commands_string(restart_commands(tmp_path / "pair.restart"))
        lmp.command("run 0")
        after = pair_rows(lmp)
    print(f"\nbefore {before}\nafter  {after}")
    assert before[(1, 2)][1] > before[(1, 2)][0]          # unloaded: dmax > delta
    assert np.array_equal(before[(1, 2)], after[(1, 2)])


FLOW_HEAD = FLOW_INPUT.split("thermo 500")[0]


def cutoff_lines(stdout):
    return re.findall(r"(?:master list distance|ghost atom) cutoff = \S+", stdout)


ATOMS_DUMP = "write_dump all custom {} id x y z vx vy vz modify format float %.17g sort id"


def flow_head(adhesion="jumpin", newton="on", data="data.dense"):
    return with_coeffs(FLOW_HEAD, adhesion).replace("${data}", str(data)).replace(
        "${newt}", newton)


def compare_atoms(path_a, path_b, box=0.016):
    """Largest |dx| / a and |dv| / v_max between two sorted atom dumps."""
    a = np.loadtxt(path_a, skiprows=9)
    b = np.loadtxt(path_b, skiprows=9)
    assert np.array_equal(a[:, 0], b[:, 0])
    dx = np.abs(min_image(a[:, 1:4] - b[:, 1:4], box)).max() / TYPE_RADII[0]
    dv = np.abs(a[:, 4:7] - b[:, 4:7]).max() / np.abs(a[:, 4:7]).max()
    return dx, dv


def history_differences(before, after):
    """Pairs whose (delta, dmax, k2, branch) differ beyond round-off (delta of a pair
    through a periodic image changes by ~1 ulp when write_restart re-wraps x)."""
    assert before.keys() == after.keys()
    scale = np.array([1e-3, 1e-3, 1e3, 1.0])
    return [k for k in before if np.any(np.abs(before[k] - after[k]) > 1e-12 * scale)]


RESTART_SETTINGS = "neighbor 1e-4 bin"     # not stored in a restart file (LAMMPS)


def test_restart_of_a_sticky_sheared_packing_keeps_coefficients_cutoff_and_every_history(
        tmp_path, dense_scene):
    """300 grains of two types (type pair 1-2 mixed, docs/model.md sec. 2 / interfaces.md),
    jump-in adhesion holding pairs beyond contact (history: dmax and touched),
    damping, plasticity, in shear flow, many contacts through periodic images.
    A restart at step 500 of 1000, written two ways: the write_restart command
    (after "run 0 post no", see the xfail test below) and "restart 500" during
    the run; each read by a new lmp process and continued for 500 steps.

    Expected: every pair compute pair/local lists has the same delta, dmax, k2
    and branch after read_restart as before write_restart (1e-12 relative:
    delta of a pair through a periodic image changes by an ulp when x is
    re-wrapped); branch-4 pairs stay on branch 4 (jump-in: touched survived);
    write_coeff prints the same coefficients for 1 1, 2 2 and the mixed 1 2;
    the pair cutoff (master list cutoff, same skin) is the same; and both
    restarts continue bit-identically to the uninterrupted run split at step
    500 with no restart at all (damping: each run's setup sees full-step
    velocities, docs/model.md sec. 8, so the split run is the reference).
    Tolerance 1e-10 relative (measured: 0)."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.split").write_text("\n".join([
        head, "restart 500 during.*.restart", "run 500", "run 500",
        ATOMS_DUMP.format("atoms.split"), ""]))
    (tmp_path / "in.write").write_text("\n".join([
        head, "run 500", LOCAL_DUMP.format("before.dump"), "write_coeff coeff.before",
        "run 0 post no", "write_restart command.restart", ""]))
    read = "\n".join([
        restart_commands("{}"), RESTART_SETTINGS, "run 0", LOCAL_DUMP.format("after.{}"),
        "write_coeff coeff.{}", "run 500", ATOMS_DUMP.format("atoms.{}"), ""])
    (tmp_path / "in.read").write_text(read.replace("{}", "${file}"))
    t0 = time.perf_counter()
    out_split = run_lammps(["-in", "in.split"], tmp_path)
    run_lammps(["-in", "in.write"], tmp_path)
    outs = {f: run_lammps(["-in", "in.read", "-var", "file", f], tmp_path)
            for f in ("command.restart", "during.500.restart")}
    elapsed = time.perf_counter() - t0

    before = local_dump(tmp_path / "before.dump")
    branches = np.bincount([int(r[3]) for r in before.values()], minlength=5)
    coeff_b = (tmp_path / "coeff.before").read_text().splitlines()[1:]
    cut = cutoff_lines(out_split)[-2:]
    print(f"\n{len(before)} listed pairs, branches 0-4: {branches.tolist()}; {cut}; "
          f"{elapsed:.1f} s")
    assert branches[1] > 10 and branches[2] > 10 and branches[4] > 10
    assert any(line.startswith("pair_coeff 1 2 ") for line in coeff_b)
    for f, out in outs.items():
        after = local_dump(tmp_path / f"after.{f}")
        bad = history_differences(before, after)
        dx, dv = compare_atoms(tmp_path / "atoms.split", tmp_path / f"atoms.{f}")
        print(f"{f}: {len(bad)} pairs with a different history; continuation vs split "
              f"run: dx/a {dx:.3g}, dv/v {dv:.3g}")
        assert bad == []
        assert (tmp_path / f"coeff.{f}").read_text().splitlines()[1:] == coeff_b
        assert cutoff_lines(out)[-2:] == cut != []
        assert dx <= 1e-10 and dv <= 1e-10


@pytest.mark.mpi
def test_restart_written_on_two_ranks_continues_on_one(tmp_path, dense_scene):
    """The restart file holds each contact's history with its atoms, whatever the
    decomposition: written by ``mpirun -np 2`` at step 500 (contacts split
    across the rank boundary) and read by one rank, the run continues like the
    one-rank run split at step 500 without any restart, up to the round-off
    of summing forces in another order (tolerance 1e-10 relative, as for
    restarts; test 1 measures such differences at ~1e-13 after 2000 steps),
    and pair/local shows the same history for every pair as before writing."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.split").write_text("\n".join([
        head, "run 500", "run 500", ATOMS_DUMP.format("atoms.split"), ""]))
    (tmp_path / "in.write").write_text("\n".join([
        head, "run 500", "run 0 post no", LOCAL_DUMP.format("before.dump"),
        "write_restart two.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("two.restart"), RESTART_SETTINGS, "run 0",
        LOCAL_DUMP.format("after.dump"), "run 500", ATOMS_DUMP.format("atoms.read"), ""]))
    run_lammps(["-in", "in.split"], tmp_path)
    out = run_lammps(["-in", "in.write"], tmp_path, nproc=2)
    assert "2 by 1 by 1 MPI processor grid" in out
    run_lammps(["-in", "in.read"], tmp_path)
    bad = history_differences(local_dump(tmp_path / "before.dump"),
                              local_dump(tmp_path / "after.dump"))
    dx, dv = compare_atoms(tmp_path / "atoms.split", tmp_path / "atoms.read")
    print(f"\n2-rank restart read on 1 rank: {len(bad)} pairs with another history; "
          f"500 steps later vs the 1-rank split run: dx/a {dx:.3g}, dv/v {dv:.3g}")
    assert bad == []
    assert dx <= 1e-10 and dv <= 1e-10


def test_write_restart_command_between_runs_keeps_histories_through_periodic_images(
        tmp_path, dense_scene):
    """interfaces.md: the history survives write_restart.  The plain sequence
    "run 500; write_restart; run 500" must continue exactly like "run 500; run
    500" (same setups, docs/model.md sec. 8), and compute pair/local must report the
    same history right after write_restart as right before it."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.plain").write_text("\n".join([
        head, "run 500", "run 500", ATOMS_DUMP.format("atoms.plain"), ""]))
    (tmp_path / "in.written").write_text("\n".join([
        head, "run 500", LOCAL_DUMP.format("before.dump"), "write_restart plain.restart",
        "run 0 post no", LOCAL_DUMP.format("after.dump"), "run 500",
        ATOMS_DUMP.format("atoms.written"), ""]))
    for name in ("plain", "written"):
        run_lammps(["-in", f"in.{name}"], tmp_path)
    bad = history_differences(local_dump(tmp_path / "before.dump"),
                              local_dump(tmp_path / "after.dump"))
    dx, dv = compare_atoms(tmp_path / "atoms.plain", tmp_path / "atoms.written")
    print(f"\nafter write_restart {len(bad)} contacts lost their history; 500 steps "
          f"later dx/a {dx:.3g}, dv/v {dv:.3g}")
    assert bad == []
    assert dx <= 1e-10 and dv <= 1e-10


def k2_rule(k1, kp, phi_f, a12, dmax, unloading="linear"):
    """docs/model.md sec. 4 step 2: k2 = k1 + (kp - k1) s, s = d/delta_p or sqrt(d/delta_p),
    d = min(dmax, delta_p), delta_p = kp phi_f a12 / (kp - k1) (eq. 11)."""
    delta_p = kp * phi_f * a12 / (kp - k1)
    s = np.minimum(dmax, delta_p) / delta_p
    return k1 + (kp - k1) * (np.sqrt(s) if unloading == "sqrt" else s)


def test_pair_coeff_after_read_restart_replaces_the_stored_coefficients(tmp_path):
    """A restart stores the coefficients, but a pair_coeff command after read_restart
    wins (LAMMPS convention; interfaces.md).  Two stuck reference grains are
    restarted at step 330 on their k2 branch with kp 500 -> 600 and kc 100 -> 60:

    * ``extract_pair`` shows the new kp, kc (and the old k1, phi_f);
    * compute pair/local shows the stored dmax unchanged, the branch and k2 of
      the new coefficients, k2 = k1 + (kp' - k1) dmax / delta_p' (docs/model.md
      sec. 4, eq. 11 with kp');
    * the force on grain 1 (setup of run 0) is f = k2' (delta - delta0') of
      mesocontact.law with the new coefficients and the stored dmax, to 1e-12
      relative (one evaluation of the same formula), and differs from the force
      of the old coefficients by far more than that."""
    p = REFERENCE
    new = Params(k1=100.0, kp=600.0, kc=60.0, phi_f=0.05)
    dt = p.contact_time(MR_REF, "kp") / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    (tmp_path / "in.write").write_text("\n".join([
        two_grain_input(p, v, dt, 0.37 * v * dt), "run 330", LOCAL_DUMP.format("before.dump"),
        "write_restart pair.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("pair.restart", p=new), "run 0", LOCAL_DUMP.format("after.dump"),
        "write_dump all custom forces.dump id x vx fx modify format float %.17g sort id", ""]))
    run_lammps(["-in", "in.write"], tmp_path)
    run_lammps(["-in", "in.read"], tmp_path)
    delta, dmax, k2_old, branch = local_dump(tmp_path / "before.dump")[(1, 2)]
    after = local_dump(tmp_path / "after.dump")[(1, 2)]
    f1 = np.loadtxt(tmp_path / "forces.dump", skiprows=9)[0, 3]

    law_new = law.contact_force(law.coeffs(new), delta, 0.0, dmax, None, A_REF, update=True)
    law_old = law.contact_force(law.coeffs(p), delta, 0.0, dmax, None, A_REF, update=True)
    f_new, f_old = float(law_new.force[0]), float(law_old.force[0])
    print(f"\nstored dmax {dmax:.6g} (delta {delta:.6g}, branch {branch:g}); k2 {k2_old:.6g} -> "
          f"{after[2]:.6g}; force on grain 1 {f1:.6g} N, law new {-f_new:.6g}, old {-f_old:.6g}")
    assert branch == 2 and int(law_new.branch[0]) == after[3] == 2
    assert after[1] == dmax and after[0] == delta
    assert after[2] == pytest.approx(k2_rule(100.0, 600.0, 0.05, A_REF, dmax), rel=1e-13)
    assert after[2] == pytest.approx(float(law_new.k2[0]), rel=1e-13)
    assert -f1 == pytest.approx(f_new, rel=1e-12)      # n points from 2 to 1: F1x = -f
    assert abs(f_new - f_old) > 1e-3 * abs(f_old)

    with lammps_session() as lmp:
        lmp.commands_string(restart_commands(tmp_path / "pair.restart", p=new))
        lmp.command("run 0")
        values = {name: lmp.extract_pair(name)[1][1] for name in ("k1", "kp", "kc", "phi_f")}
    assert values == {"k1": 100.0, "kp": 600.0, "kc": 60.0, "phi_f": 0.05}


EXPLICIT_12 = "120 700 50 0.03 damping 0.004 unloading sqrt adhesion reversible 9e-5 2.5"
PAIR_NAMES = ("k1", "kp", "kc", "phi_f", "gamma_n", "fa", "kca")


def extract_all(lmp):
    return {name: np.array(lmp.extract_pair(name)) for name in PAIR_NAMES}


def test_write_data_and_read_data_keep_every_pair_coeff_and_keyword(tmp_path, dense_scene):
    """write_data writes the pair_coeff lines (Pair Coeffs: I I; with "pair ij":
    PairIJ Coeffs, every I J), with every keyword: damping, unloading,
    adhesion.  The scene sets 1 1 and 2 2 (linear unloading, reversible
    adhesion) and 1 2 explicitly with its own numbers and ``unloading sqrt``.

    Expected: a data file read back (pair_style before read_data) gives the same
    extract_pair values for all type pairs (exact: 17 significant digits);
    with "pair ij" the sqrt rule of 1 2 survives: after 200 steps in both the
    original and the re-read system the trajectories agree to 1e-12 relative,
    and unloading 1-2 contacts have k2 = k1 + (kp - k1) sqrt(dmax / delta_p)
    (eq. 42, docs/model.md sec. 4) with the explicit 1 2 numbers; with "pair ii"
    only I I is written and 1 2 is mixed again by the rule of interfaces.md
    (LAMMPS write_data semantics)."""
    copy_scene(dense_scene, "reversible", tmp_path)
    settings = "\n".join(["comm_modify vel yes", "neighbor 1e-4 bin", "fix 1 all nve/sphere",
                          "timestep 2e-6", "compute pl all pair/local p1 p2 p3 p4",
                          "compute pid all property/local patom1 patom2"])
    base = "\n".join(["units si", "atom_style sphere", "atom_modify map array",
                      "boundary p p p"])
    with lammps_session() as lmp:
        lmp.commands_string("\n".join([
            base, f"read_data {tmp_path / 'data.dense'}",
            "pair_style gran/luding", f"pair_coeff 1 1 {coeffs_line(1, 'reversible')}",
            f"pair_coeff 2 2 {coeffs_line(2, 'reversible')}", f"pair_coeff 1 2 {EXPLICIT_12}",
            settings, "run 0",
            f"write_data {tmp_path / 'd.ij'} pair ij", f"write_data {tmp_path / 'd.ii'}"]))
        original = extract_all(lmp)
        lmp.command("run 200")
        a = atoms(lmp)
    text_ij = (tmp_path / "d.ij").read_text()
    text_ii = (tmp_path / "d.ii").read_text()
    line12 = re.search(r"^1 2 (.*)$", text_ij, re.M).group(1)
    print(f"\nPairIJ 1 2: {line12}")
    assert "PairIJ Coeffs # gran/luding" in text_ij and "Pair Coeffs # gran/luding" in text_ii
    assert "unloading sqrt" in line12 and "damping 0.004" in line12
    assert "adhesion reversible" in line12

    with lammps_session() as lmp:
        lmp.commands_string("\n".join([base, "pair_style gran/luding",
                                       f"read_data {tmp_path / 'd.ij'}", settings, "run 0"]))
        reread = extract_all(lmp)
        lmp.command("run 200")
        b = atoms(lmp)
        rows = pair_rows(lmp)
        box = lmp_box(lmp)[1]
    for name in PAIR_NAMES:
        assert np.array_equal(reread[name], original[name]), name
    dx = np.abs(min_image(a["x"] - b["x"], box)).max() / TYPE_RADII[0]
    dv = np.abs(a["v"] - b["v"]).max() / np.abs(a["v"]).max()
    # unloading 1-2 contacts follow the sqrt rule of the explicit 1 2 line
    tid = dict(zip(b["id"], b["type"]))
    rad = dict(zip(b["id"], b["radius"]))
    k2_12 = [(r[2], k2_rule(120.0, 700.0, 0.03, 2 * rad[i] * rad[j] / (rad[i] + rad[j]),
                            r[1], "sqrt"))
             for (i, j), r in rows.items() if r[3] == 2 and tid[i] != tid[j]]
    worst = max(abs(k - e) / e for k, e in k2_12)
    print(f"re-read vs original after 200 steps: dx/a {dx:.3g}, dv/v {dv:.3g}; "
          f"{len(k2_12)} unloading 1-2 contacts, worst k2 vs eq. 42 {worst:.3g}")
    assert dx <= 1e-12 and dv <= 1e-12
    assert len(k2_12) >= 5 and worst <= 1e-13

    with lammps_session() as lmp:
        lmp.commands_string("\n".join([base, "pair_style gran/luding",
                                       f"read_data {tmp_path / 'd.ii'}", settings, "run 0"]))
        ii = extract_all(lmp)
    for name in PAIR_NAMES:
        assert ii[name][1][1] == original[name][1][1] and ii[name][2][2] == original[name][2][2]
    h = lambda x, y: 2 * x * y / (x + y)  # noqa: E731
    assert ii["k1"][1][2] == pytest.approx(h(100.0, 150.0), rel=1e-15)
    assert ii["phi_f"][1][2] == pytest.approx(0.045, rel=1e-15)
    assert ii["fa"][1][2] == pytest.approx(math.sqrt(1e-4 * 8e-5), rel=1e-15)


# ============================================================= 3. mixtures
THREE_TYPES = {
    1: dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, gamma_n=0.002, fa=1e-4, kca=2.0),
    2: dict(k1=150.0, kp=600.0, kc=80.0, phi_f=0.04, gamma_n=0.0, fa=4e-5, kca=3.0),
    3: dict(k1=80.0, kp=80.0, kc=0.0, phi_f=0.1, gamma_n=0.005, fa=9e-5, kca=1.5),
}
EXPLICIT_23 = dict(k1=130.0, kp=300.0, kc=40.0, phi_f=0.07, gamma_n=0.003, fa=6e-5, kca=2.2)


def coeff_args(c):
    args = f"{c['k1']!r} {c['kp']!r} {c['kc']!r} {c['phi_f']!r}"
    if c["gamma_n"] > 0:
        args += f" damping {c['gamma_n']!r}"
    return args + f" adhesion reversible {c['fa']!r} {c['kca']!r}"


def test_unset_type_pairs_follow_the_mixing_rule_of_interfaces_md():
    """interfaces.md: unset I != J pairs are mixed from I I and J J: k1, kp, kc,
    kca and gamma_n by the harmonic mean 2ab/(a+b) (0 if one is 0: kc of an
    elastic type, gamma_n of an undamped one), phi_f by the arithmetic mean, fa
    by the geometric mean; an explicitly set pair (2 3) keeps its own numbers.
    Checked through extract_pair after init (mixing happens at init), for both
    index orders; the expected values are computed here.  Exact up to the
    rounding of one mean (1e-15 relative)."""
    with lammps_session() as lmp:
        lmp.commands_string("\n".join([
            "units si", "atom_style sphere", "atom_modify map array", "comm_modify vel yes",
            "region box block 0 0.01 0 0.01 0 0.01", "create_box 3 box",
            "create_atoms 1 single 0.002 0.005 0.005 units box",
            "create_atoms 2 single 0.005 0.005 0.005 units box",
            "create_atoms 3 single 0.008 0.005 0.005 units box",
            "set type * diameter 0.002", "set type * density 2000", "pair_style gran/luding"]
            + [f"pair_coeff {t} {t} {coeff_args(c)}" for t, c in THREE_TYPES.items()]
            + [f"pair_coeff 2 3 {coeff_args(EXPLICIT_23)}", "run 0"]))
        got = {name: lmp.extract_pair(name) for name in THREE_TYPES[1]}
    harmonic = lambda a, b: 0.0 if a == 0 or b == 0 else 2 * a * b / (a + b)  # noqa: E731
    rule = dict(k1=harmonic, kp=harmonic, kc=harmonic, kca=harmonic, gamma_n=harmonic,
                phi_f=lambda a, b: 0.5 * (a + b), fa=lambda a, b: math.sqrt(a * b))
    worst = 0.0
    for i in (1, 2, 3):
        for j in (1, 2, 3):
            for name, mix in rule.items():
                if i == j:
                    expected = THREE_TYPES[i][name]
                elif {i, j} == {2, 3}:
                    expected = EXPLICIT_23[name]
                else:
                    expected = mix(THREE_TYPES[i][name], THREE_TYPES[j][name])
                value = got[name][i][j]
                err = abs(value - expected) / max(abs(expected), 1e-300)
                worst = max(worst, err)
                assert err <= 1e-15, (name, i, j, value, expected)
    print(f"\nmixing: worst relative difference {worst:.3g}; kc(1,3) = {got['kc'][1][3]}, "
          f"gamma_n(1,2) = {got['gamma_n'][1][2]}, fa(1,2) = {got['fa'][1][2]:.6g}")
    assert got["kc"][1][3] == 0.0 and got["gamma_n"][1][2] == 0.0


@pytest.mark.parametrize("chi", [0.3, 0.8, 2.0])
def test_unequal_grains_rebound_by_eqs_27_28_with_their_own_a12_and_mr(chi):
    """Grain 1: a1 = 1.1 mm, 2000 kg/m^3; grain 2: a2 = 0.6 mm, 3500 kg/m^3.  The law
    uses the reduced radius a12 = 2 a1 a2 / (a1 + a2) in delta_p (eq. 11) and the
    collision the reduced mass mr = m1 m2 / (m1 + m2) (docs/model.md sec. 1), so
    chi = v / v_p with v_p = sqrt(k1/mr) kp/(kp - k1) phi_f a12 (eq. 13), and
    e follows eq. 27 / 28 (reference set eta = 4, beta = 1; chi = 0.8 is in the
    sticking window, e = 0).  dt = t_c(kp)/1000: the discretisation error of e
    is O(dt^2) ~ 1e-6 (measured 4e-7); tolerance 1e-5."""
    a1, a2, rho1, rho2 = 1.1e-3, 0.6e-3, 2000.0, 3500.0
    m1, m2 = 4 / 3 * math.pi * a1**3 * rho1, 4 / 3 * math.pi * a2**3 * rho2
    mr, a12 = m1 * m2 / (m1 + m2), 2 * a1 * a2 / (a1 + a2)
    p = REFERENCE
    v_p = math.sqrt(p.k1 / mr) * p.kp / (p.kp - p.k1) * p.phi_f * a12
    dt = math.pi * math.sqrt(mr / p.kp) / 1000
    r = impact(p, a1, rho1, chi * v_p, engine="lammps", dt=dt, radius2=a2, density2=rho2)
    expected = closed_form_en(4.0, 1.0, chi)
    print(f"\nchi {chi}: e = {r.e:.7f}, eq. 27/28: {expected:.7f}, a12 {a12:.4g}, mr {mr:.4g}")
    assert r.chi == pytest.approx(chi, rel=1e-12)
    assert abs(r.e - expected) <= 1e-5
    assert r.stuck == (expected == 0.0)


@pytest.mark.parametrize("chi", [0.3, 2.0])
def test_grain_on_a_large_frozen_substrate_grain_follows_eq27_with_mr_m1(chi):
    """A grain hits a 50x larger grain held by fix freeze: the substrate has infinite
    effective mass, so mr = m1 (docs/model.md sec. 1), and a12 = 2 a1 50 a1 / 51 a1.
    e = eq. 27 / 28 with chi = v / v_p(m1, a12); tolerance 1e-5 as above."""
    a1 = A_REF
    m1 = sphere_mass(a1, RHO_REF)
    a12 = 2 * a1 * 50 * a1 / (51 * a1)
    p = REFERENCE
    v_p = math.sqrt(p.k1 / m1) * p.kp / (p.kp - p.k1) * p.phi_f * a12
    dt = math.pi * math.sqrt(m1 / p.kp) / 1000
    r = impact(p, a1, RHO_REF, chi * v_p, engine="lammps", dt=dt, radius2=50 * a1, frozen=True)
    expected = closed_form_en(4.0, 1.0, chi)
    print(f"\nchi {chi}: e = {r.e:.7f}, eq. 27/28: {expected:.7f}")
    assert r.chi == pytest.approx(chi, rel=1e-12)
    assert abs(r.e - expected) <= 1e-5


POUR_INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary p p f
comm_modify vel yes
region box block 0 0.01 0 0.01 0 0.03
create_box 2 box
lattice sc 0.00125
region floor block 0 0.01 0 0.01 0 0.0005 units box
create_atoms 2 region floor
set type 2 diameter 0.001
set type 2 density 2000
group floor type 2
pair_style gran/luding
pair_coeff 1 1 100 500 100 0.05 damping 0.003 adhesion reversible 1e-5 1
pair_coeff 2 2 200 500 100 0.05 damping 0.003 adhesion reversible 1e-5 1
neighbor 2e-4 bin
region ins block 0 0.01 0 0.01 0.012 0.028 units box
fix ins all pour 150 1 4767 region ins diam poly 3 0.0008 0.3 0.0014 0.4 0.002 0.3 &
    dens 2000 2500 vel 0 0 0 0 -0.5
fix g all gravity 30 vector 0 0 -1
fix 1 all nve/sphere
fix fr floor freeze
fix bottom all wall/reflect zlo EDGE
timestep 4e-6
compute pl all pair/local p1 p4
compute pid all property/local patom1 patom2
"""


def brute_force_pairs(x, radius, reach_extra, box_xy):
    """All pairs (id_i < id_j, as atom indices) with |r_i - r_j| < a_i + a_j + extra,
    periodic in x and y (minimum image), by an O(N^2) search."""
    d = x[:, None, :] - x[None, :, :]
    d[..., :2] -= box_xy * np.rint(d[..., :2] / box_xy)
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    i, j = np.nonzero(np.triu(r < radius[:, None] + radius[None, :] + reach_extra, 1))
    return i, j


def test_fix_pour_polydisperse_grains_have_complete_contact_lists(tmp_path):
    """fix pour inserts grains of diameters 0.8, 1.4 and 2 mm (30/40/30 %) onto a
    frozen floor of 1 mm grains (on a reflecting wall).  No poured grain exists when the pair style is
    initialised: the cutoff must come from the largest radius pour announces
    (1 mm), as in gran/hooke/history, or contacts between big grains would be
    missing.  At four times during pouring and settling, the set of pairs that
    compute pair/local reports in contact (branches 1-3) or in the adhesion
    range (branch 4) must equal the set found by brute force from the
    positions: |r_i - r_j| < a_i + a_j, resp. < a_i + a_j + fa/kca (docs/model.md
    secs. 1, 5)."""
    log = tmp_path / "log.pour"
    reach = 1e-5 / 1.0
    checks = []
    with lammps_session(log=str(log)) as lmp:
        lmp.commands_string(POUR_INPUT)
        for _ in range(4):
            lmp.command("run 2500")
            a = atoms(lmp)
            lo, box = lmp_box(lmp)
            idx = {int(t): k for k, t in enumerate(a["id"])}
            listed = {k: r for k, r in pair_rows(lmp).items() if r[1] > 0}
            contact = {k for k, r in listed.items() if r[1] in (1, 2, 3)}
            i, j = brute_force_pairs(a["x"], a["radius"], 0.0, box[:2])
            brute = {(int(min(a["id"][p], a["id"][q])), int(max(a["id"][p], a["id"][q])))
                     for p, q in zip(i, j)}
            i, j = brute_force_pairs(a["x"], a["radius"], reach, box[:2])
            brute_range = {(int(min(a["id"][p], a["id"][q])), int(max(a["id"][p], a["id"][q])))
                           for p, q in zip(i, j)}
            big = sum(a["radius"][idx[m]] == 1e-3 and a["radius"][idx[n]] == 1e-3
                      for m, n in brute)
            checks.append((len(a["id"]), len(brute), len(brute_range), big,
                           contact == brute, set(listed) == brute_range))
    cutoff = float(re.findall(r"master list distance cutoff = (\S+)", log.read_text())[-1])
    print(f"\nmaster list cutoff {cutoff:.6g} m (2 a_max + |delta_a| + skin = "
          f"{2e-3 + reach + 2e-4:.6g}); (atoms, contacts, in range, big-big contacts, "
          f"contacts equal, in-range equal) per check: {checks}")
    assert cutoff >= 2e-3 + reach + 2e-4 - 1e-12
    assert all(c[4] and c[5] for c in checks)
    assert checks[-1][0] == 64 + 150 and checks[-1][3] >= 3


# ========================================================== 4. diagnostics
def pair_geometry(a, keys, box):
    """Per listed pair (id_i < id_j): indices, min-image separation, r, delta, vn, a12."""
    index = {int(t): k for k, t in enumerate(a["id"])}
    i = np.array([index[k[0]] for k in keys])
    j = np.array([index[k[1]] for k in keys])
    d = min_image(a["x"][i] - a["x"][j], box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    ri, rj = a["radius"][i], a["radius"][j]
    vn = -np.einsum("ij,ij->i", a["v"][i] - a["v"][j], d) / r
    return i, j, d, r, ri + rj - r, vn, 2 * ri * rj / (ri + rj)


def law_table(adhesion):
    """Params per type pair, 0: 1-1, 1: 2-2, 2: 1-2 (mixed by Params.mixed)."""
    tp = type_params(adhesion)
    return [tp[1], tp[2], tp[1].mixed(tp[2])]


def type_pair_index(ti, tj):
    return np.where(ti == tj, ti - 1, 2)


def test_pair_local_and_thermo_pe_report_the_running_contact_state(dense_scene):
    """A sheared dense packing of two grain types (reversible adhesion with a long
    range, damping, plasticity), checked at steps 400, 800 and 1200 (each time
    after a "run 0", which changes neither x, v nor the history):

    * p1 = delta = a_i + a_j - |r_i - r_j| from the positions (docs/model.md sec. 1),
      to 8 ulp of a_i + a_j; every pair within a_i + a_j + |delta_a| is listed
      with branch > 0 and every other listed pair has branch 0 (brute force);
    * branch codes (interfaces.md): 1-3 only in contact, 4 only for
      delta_a < delta <= 0; 1 (loading) has dmax = delta, 2 has dmax > delta,
      3 (tensile) has delta_min(dmax) = (k2 - k1)/(k2 + kc) dmax = delta (eq. 9);
    * p3 = k2 = k1 + (kp - k1) min(dmax, delta_p)/delta_p (docs/model.md sec. 4,
      eq. 10; 0 out of contact), coefficients mixed per interfaces.md;
    * the force and energy of each pair and its branch equal mesocontact.law
      evaluated on the same state (delta, vn from positions and velocities,
      dmax = p2), to 1e-12 of the largest value.  Branches: a pair whose dmax
      was lowered on the tensile branch sits on f_hys = -kc delta to round-off
      when re-evaluated; C++ then reports 3 (luding_contact.h: within 1e-12
      k2 delta of the line), the NumPy law 2 or 3 by the sign of the round-off
      (law.py: strictly below).  Allowed only there, within 1e-9 k2 delta;
    * thermo pe = sum over all pairs of the recoverable energy of docs/model.md
      sec. 7, computed in Python from LAMMPS's positions and dmax, to 1e-12."""
    table = law_table("reversible")
    counts = np.zeros(5, int)
    ambiguous = 0
    with lammps_session() as lmp:
        lmp.commands_string(flow_head("reversible", data=dense_scene("reversible")))
        lmp.commands_string("compute pe all pair/local eng force\n"
                            "thermo_style custom step pe\nthermo 400")
        for _ in range(3):
            # "run 0" refreshes the ghost atoms: between steps a ghost still holds the
            # half-step velocity of its owner (forward comm precedes final_integrate),
            # so the damping term of pair/local would differ for pairs with a ghost
            lmp.command("run 400")
            lmp.command("run 0 post no")
            a = atoms(lmp)
            lo, box = lmp_box(lmp)
            rows = pair_rows(lmp)
            en = pair_rows(lmp, values="pe")
            pe_lammps = lmp.get_thermo("pe")
            keys = sorted(rows)
            vals = np.array([rows[k] for k in keys])
            ef = np.array([en[k] for k in keys])
            i, j, d, r, delta, vn, a12 = pair_geometry(a, keys, box)
            tpi = type_pair_index(a["type"][i], a["type"][j])
            c = law.coeffs(table, tpi)
            da = -c.fa / c.kca
            p1, p2, p3, br = vals.T
            br = br.astype(int)
            counts += np.bincount(br, minlength=5)
            contact, beyond, off = br >= 1, br == 4, br == 0
            contact &= br <= 3
            assert np.all(delta[contact] > 0.0)
            assert np.all((delta[beyond] > da[beyond]) & (delta[beyond] <= 0.0))
            assert np.all(delta[off] <= da[off])
            assert np.all(np.abs(p1 - delta)[~off] <= 8 * EPS * (r + delta)[~off])
            assert np.all(p2[br >= 4] == 0.0) and np.all(p3[br >= 4] == 0.0)
            assert np.all(p2[off] == 0.0) and np.all(p3[off] == 0.0)
            # history overlap and k2 (docs/model.md sec. 4)
            load, k2b, tens = br == 1, br == 2, br == 3
            assert np.all(np.abs(p2 - p1)[load] <= EPS * p1[load])
            assert np.all(p2[k2b] > p1[k2b])
            k2 = k2_rule(c.k1, c.kp, c.phi_f, a12, p2)
            assert np.all(np.abs(p3 - k2)[contact] <= 1e-13 * k2[contact])
            dmin = (k2 - c.k1) / (k2 + c.kc) * p2
            assert np.all(np.abs(dmin - p1)[tens] <= 1e-12 * p1[tens])
            # the NumPy law on the same state; its delta is p1 (checked above to be the
            # geometric overlap within 8 ulp: a pair through a periodic image differs by
            # an ulp, enough to flip loading/unloading at delta = dmax, where f is continuous)
            res = law.contact_force(c, np.where(off, delta, p1), vn, p2, None, a12, update=True)
            fscale, escale = np.abs(ef[:, 1]).max(), np.abs(ef[:, 0]).max()
            assert np.all(np.abs(res.force - ef[:, 1]) <= 1e-12 * fscale)
            assert np.all(np.abs(res.energy - ef[:, 0]) <= 1e-12 * escale)
            # the C++ law reports a pair sitting on the tensile line to round-off
            # (f_hys + kc delta <= 1e-12 k2 delta, a contact whose dmax was just
            # lowered) as branch 3; mesocontact.law only if strictly below it
            fhys = np.where(contact, k2 * (p1 - (1 - c.k1 / k2) * p2), 0.0)
            on_line = np.abs(fhys + c.kc * p1) <= 1e-9 * k2 * np.abs(p1)
            differ = res.branch != br
            ambiguous += np.count_nonzero(differ)
            assert np.all(on_line[differ] & (br[differ] == 3) & (res.branch[differ] == 2))
            # thermo pe: brute force over all pairs within reach, dmax from p2
            n = len(a["id"])
            ii, jj = np.triu_indices(n, 1)
            dd = min_image(a["x"][ii] - a["x"][jj], box)
            rr = np.sqrt(np.einsum("ij,ij->i", dd, dd))
            tp_all = type_pair_index(a["type"][ii], a["type"][jj])
            c_all = law.coeffs(table, tp_all)
            dl = a["radius"][ii] + a["radius"][jj] - rr
            near = dl > -c_all.fa / c_all.kca
            near_keys = list(zip(a["id"][ii][near].tolist(), a["id"][jj][near].tolist()))
            assert set(near_keys) == {k for k, b in zip(keys, br) if b > 0}
            dmax_all = np.array([rows[k][1] if k in rows else 0.0 for k in near_keys])
            c_near = law.coeffs(table, tp_all[near])
            ri, rj = a["radius"][ii][near], a["radius"][jj][near]
            e = law.contact_force(c_near, dl[near], 0.0, dmax_all, None,
                                  2 * ri * rj / (ri + rj), update=True).energy
            pe_python = float(np.sum(e))
            print(f"\nstep {lmp.get_thermo('step'):.0f}: branches {np.bincount(br, minlength=5)}, "
                  f"thermo pe {pe_lammps:.12g} J, sec. 7 sum {pe_python:.12g} J "
                  f"(rel. diff {abs(pe_lammps - pe_python) / abs(pe_python):.2g})")
            assert abs(pe_lammps - pe_python) <= 1e-12 * np.sum(np.abs(e))
    print(f"branch counts over the three checks: {counts.tolist()}; "
          f"on the tensile line, C++ 3 / law 2: {ambiguous}")
    assert np.all(counts[1:] >= 5)


# ================================================================ 5. energy
def two_grain_energy(p, v, dt, nsteps, gap, tmp_path, tag):
    """ke + pe per step of a head-on two-grain collision (LAMMPS thermo ke and pe)."""
    rec = tmp_path / f"energy_{tag}.txt"
    with lammps_session() as lmp:
        lmp.commands_string(two_grain_input(p, v, dt, gap, record=str(rec)))
        lmp.command(f"run {nsteps}")
    rows = load_record(rec)
    return rows[:, 5] + rows[:, 6], rows


ELASTIC_ADHESIVE = Params(k1=100.0, kp=100.0, kc=100.0, phi_f=0.05, adhesion="reversible",
                          fa=5e-5, kca=100.0)


def test_energy_is_conserved_to_order_dt2_without_dissipation(tmp_path):
    """kp = k1 (no plasticity, docs/model.md sec. 2), no damping, reversible adhesion
    (a continuous force: -fa - kca delta out to delta_a = -fa/kca = -5e-7 m):
    ke + pe of docs/model.md sec. 7 is conserved up to the velocity-Verlet error,
    O(dt^2) (sec. 7).  Impact at 3 v_f^a (eq. 20), so the pair separates.

    The error of a collision depends on where the kinks of the force (delta = 0
    and delta_a) fall within a time step, so it is measured over 24 phases of
    the initial gap, for dt = t_c/400 and t_c/800 (t_c = pi sqrt(mr/k1)): the
    rms net drift (after the collision) and the largest deviation during it
    both fall by 4 when dt halves (accepted: 3 to 5.3, measured ~4.3 and ~3.9).
    At dt = t_c/2000 both are below 1e-4 relative (the required bound;
    measured ~1e-6).  The time step resolves the adhesion range (~130 steps
    to cross it at t_c/400): were the range narrower than v dt, the force would
    act like a jump and the error would be O(dt) (cf. the jump-in tests)."""
    p = ELASTIC_ADHESIVE
    tc = math.pi * math.sqrt(MR_REF / p.k1)
    v = 3.0 * p.v_f_a(MR_REF)
    reach = -p.delta_a

    def sweep(f, phases):
        dt = tc / f
        n = int(1.3 * tc / dt + 3 * reach / (v * dt))
        net, dev = [], []
        for k, ph in enumerate(phases):
            e, rows = two_grain_energy(p, v, dt, n, reach + ph * v * dt, tmp_path, f"{f}_{k}")
            gap = 2 * A_REF - (rows[-1, 2] - rows[-1, 1])
            assert gap < -reach            # separated: out of the adhesion range again
            net.append((e[-1] - e[0]) / e[0])
            dev.append(np.abs(e - e[0]).max() / e[0])
        return np.sqrt(np.mean(np.square(net))), max(dev)

    phases = (np.arange(24) + 0.5) / 24
    t0 = time.perf_counter()
    net1, dev1 = sweep(400, phases)
    net2, dev2 = sweep(800, phases)
    net3, dev3 = sweep(2000, [0.37])
    print(f"\nrms net drift {net1:.3g} (t_c/400), {net2:.3g} (t_c/800): ratio {net1 / net2:.2f}; "
          f"max deviation {dev1:.3g}, {dev2:.3g}: ratio {dev1 / dev2:.2f}; at t_c/2000: net "
          f"{net3:.3g}, max deviation {dev3:.3g}; {time.perf_counter() - t0:.1f} s")
    assert 3.0 <= net1 / net2 <= 5.3
    assert 3.0 <= dev1 / dev2 <= 5.3
    assert net3 <= 1e-4 and dev3 <= 1e-4


def largest_rise(e):
    """max over t of E(t) - min_{s <= t} E(s): how far ke + pe ever climbs back."""
    return float(np.max(e - np.minimum.accumulate(e)))


@pytest.mark.parametrize("damping", [0.0, 5e-3])
def test_energy_never_rises_beyond_the_verlet_fluctuation_with_dissipation(tmp_path, damping):
    """Plasticity (kp = 5 k1), the tensile branch, reversible adhesion and (here)
    damping only dissipate: in exact dynamics ke + pe never increases
    (docs/model.md sec. 7).  Velocity Verlet adds a bounded O(dt^2) fluctuation:
    for a linear spring the full-step energy oscillates by (omega dt)^2 / 4 of
    the spring energy, and the stiffest branch is kp, so any rise of ke + pe
    must stay below (omega_p dt)^2 / 4 E0, omega_p = sqrt(kp / mr).  Checked for a
    rebound (chi = 0.3), a sticking pair (chi = 0.8, inside [0.5, 1.1547]) and a
    collision beyond the plastic limit (chi = 2), at dt = t_c(kp)/50 and
    t_c(kp)/100, over 8 contact times (measured: at most 0.75 of the bound)."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=damping,
               adhesion="reversible", fa=5e-5, kca=100.0)
    tc = p.contact_time(MR_REF, "kp")
    results = []
    for chi in (0.3, 0.8, 2.0):
        v = chi * p.v_p(MR_REF, A_REF)
        for f in (50, 100):
            dt = tc / f
            e, _ = two_grain_energy(p, v, dt, 8 * f, -p.delta_a + 0.37 * v * dt, tmp_path,
                                    f"{chi}_{f}")
            bound = (math.pi / f) ** 2 / 4 * e[0]       # (omega_p dt)^2 / 4 E0
            results.append((chi, f, largest_rise(e) / bound, e[-1] / e[0]))
            assert largest_rise(e) <= bound, (chi, f)
            assert e[-1] < e[0]
    print("\n(chi, t_c/dt, rise / bound, E_end / E0): "
          + "; ".join(f"({c}, {f}, {r:.2f}, {q:.3g})" for c, f, r, q in results))


# ==================================================== 6. force-style check
YAML_INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary p p p
newton ${newt}
comm_modify vel yes
read_data data.yaml
pair_style gran/luding
pair_coeff 1 1 COEFF1
pair_coeff 2 2 COEFF2
neighbor 1e-4 bin
fix 1 all nve/sphere
timestep DT
"""
YAML_OUTPUT = """\
compute pl all pair/local p1 p2 p3 p4
compute pid all property/local patom1 patom2
compute pv all pressure NULL pair
thermo_style custom step pe c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6]
thermo 1000
"""
YAML_SNAPSHOT = """\
write_dump all custom atoms.TAG id x y z vx vy vz fx fy fz modify format float %.17g sort id
write_dump all local pairs.TAG c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] &
    modify format float %.17g
print "$(pe:%.17g) $(c_pv[1]:%.17g) $(c_pv[2]:%.17g) $(c_pv[3]:%.17g) &
    $(c_pv[4]:%.17g) $(c_pv[5]:%.17g) $(c_pv[6]:%.17g)" file thermo.TAG screen no
"""


def snapshot(tag):
    return YAML_SNAPSHOT.replace("TAG", tag)


def reference_virial(ev, x, box, volume):
    """Pair part of the pressure tensor (xx yy zz xy xz yz) = sum_pairs r_ij (x) F_ij / V."""
    i, j = ev.index[:, 0], ev.index[:, 1]
    d = min_image(x[i] - x[j], box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    w = ev.f / r
    return np.array([np.sum(w * d[:, a] * d[:, b]) for a, b in
                     ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]) / volume


@pytest.mark.parametrize("newton", ["on", "off"])
def test_mixed_packing_forces_virial_energy_match_the_reference_engine(tmp_path, newton):
    """In the spirit of LAMMPS's force-style yaml tests: 64 grains of two types
    (a = 1.0 and 1.1 mm +-3 %, 2000 and 2500 kg/m^3) on a jittered lattice of
    spacing 2.12 mm, so 2-2 pairs start overlapping, 1-2 pairs straddle contact
    and the adhesion range, 1-1 pairs are apart; reversible adhesion, damping,
    plasticity, type pair 1-2 mixed; random velocities.  LAMMPS (newton on or
    off) against mesocontact.engines.reference.ReferenceEngine (independent NumPy code
    with its own neighbour search, mixing via Params.mixed and integrator):

    * setup at step 0 (run 0; no history): per-atom forces, pair virial
      (compute pressure NULL pair, 6 components) and pe;
    * step 40 (run 40): positions, velocities, the forces of that step, its
      virial (reference: the step's evaluation at x_40, v_39.5 and the history
      before the step) and pe, every contact's dmax and branch;
    * setup at step 40 (run 0 post no, which also sidesteps the write_restart
      bug of the xfail test above), then write_restart; a new lmp process
      reads it: its setup, then run 40 to step 80, the same again.

    Tolerances: setups 1e-12 of the largest value (one evaluation of the same
    formulas in a different order); after 40 and 80 steps 1e-9 (round-off
    grows, measured ~1e-13).  At the setups every pair in range has the same
    branch as in the reference, except pairs on the tensile line after a
    reset (C++ reports 3, the NumPy law 2 or 3, see the diagnostics test)."""
    x, radius, types, box = lattice_packing(4, 2.12e-3, seed=7, radii=(1.0e-3, 1.1e-3))
    v = np.random.default_rng(8).normal(0.0, 0.05, x.shape)
    write_data(tmp_path / "data.yaml", x, v, radius, types, box)
    dt = 4e-6
    head = with_coeffs(YAML_INPUT, "reversible").replace("DT", repr(dt)).replace(
        "${newt}", newton)
    (tmp_path / "in.write").write_text("\n".join([
        head, YAML_OUTPUT, "run 0", snapshot("s0"), "run 40", snapshot("r40"),
        "run 0 post no", snapshot("s40"), "write_restart yaml.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        "read_restart yaml.restart", "comm_modify vel yes", "neighbor 1e-4 bin",
        "fix 1 all nve/sphere", YAML_OUTPUT, "run 0", snapshot("t40"), "run 40",
        snapshot("r80"), ""]))
    t0 = time.perf_counter()
    run_lammps(["-in", "in.write"], tmp_path)
    run_lammps(["-in", "in.read"], tmp_path)
    t_lammps = time.perf_counter() - t0

    tp = type_params("reversible")
    engine = ReferenceEngine(x, v, radius, masses(radius, types), {(1, 1): tp[1], (2, 2): tp[2]},
                             dt, types=types, box=(box, box, box), skin=1e-4)
    volume = box**3

    def expected_setup():
        ev = engine.evaluate(engine.x, engine.v, engine.history, update=False)
        branches = {(int(a), int(b)): int(br) for (a, b), br in zip(ev.pairs, ev.branch)}
        return (ev.forces, reference_virial(ev, engine.x, box, volume), ev.pe, engine.history,
                engine.x.copy(), engine.v.copy(), branches)

    def expected_steps(n):
        engine.setup()
        for _ in range(n - 1):
            engine.step()
        before = engine.history
        engine.step()
        v_half = engine.v - 0.5 * dt * engine.f / engine.mass[:, None]
        ev = engine.evaluate(engine.x, v_half, before, update=True)
        assert np.allclose(ev.forces, engine.f, rtol=0, atol=1e-14 * np.abs(engine.f).max())
        return (engine.f.copy(), reference_virial(ev, engine.x, box, volume), engine.pe,
                engine.history, engine.x.copy(), engine.v.copy(), None)

    t0 = time.perf_counter()
    checks = [("s0", expected_setup(), 1e-12)]
    checks.append(("r40", expected_steps(40), 1e-9))
    checks.append(("s40", expected_setup(), 1e-9))
    checks.append(("t40", checks[-1][1], 1e-9))
    checks.append(("r80", expected_steps(40), 1e-9))
    t_ref = time.perf_counter() - t0

    report = []
    seen = np.zeros(5, int)
    flips = 0
    for tag, (forces, virial, pe, history, xe, ve, branches), tol in checks:
        a = np.loadtxt(tmp_path / f"atoms.{tag}", skiprows=9)
        thermo = np.array((tmp_path / f"thermo.{tag}").read_text().split(), dtype=float)
        pairs = local_dump(tmp_path / f"pairs.{tag}")
        df = np.abs(a[:, 7:10] - forces).max() / np.abs(forces).max()
        dx = np.abs(min_image(a[:, 1:4] - xe, box)).max()
        dv = np.abs(a[:, 4:7] - ve).max() / np.abs(ve).max()
        dw = np.abs(thermo[1:] - virial).max() / np.abs(virial).max()
        dpe = abs(thermo[0] - pe) / abs(pe)
        # p2 is the history after loading, max(stored dmax, delta), on branches 1-2
        # (at step 0 nothing is stored yet); on branch 3 it is lowered below it
        contacts = {k: r for k, r in pairs.items() if 1 <= r[3] <= 3}
        stored = {k: history.get(k, (0.0, 0))[0] for k in contacts}
        ddmax = max(abs(r[1] - max(stored[k], r[0])) for k, r in contacts.items() if r[3] < 3)
        seen += np.bincount([int(r[3]) for r in pairs.values()], minlength=5)
        report.append(f"{tag}: F {df:.2g}, virial {dw:.2g}, pe {dpe:.2g}, dmax {ddmax:.2g} m, "
                      f"x {dx:.2g} m, v {dv:.2g}")
        assert set(history) <= set(contacts)
        assert all(r[1] <= stored[k] * (1 + 1e-12) for k, r in contacts.items() if r[3] == 3)
        if branches is not None:
            # setups: same branch as the reference evaluation of the same state, but
            # for pairs on the tensile line (C++ reports 3, the NumPy law 2 or 3)
            lammps_b = {k: int(r[3]) for k, r in pairs.items() if r[3] > 0}
            assert lammps_b.keys() == branches.keys()
            diff = [(lammps_b[k], branches[k]) for k in branches if lammps_b[k] != branches[k]]
            assert set(diff) <= {(3, 2)}, diff
            flips += len(diff)
        assert df <= tol and dw <= tol and dpe <= tol, (tag, df, dw, dpe)
        assert ddmax <= tol * 1e-4             # dmax ~ 1e-4 m
        if tag != "s0":
            assert dx <= tol * box and dv <= tol, (tag, dx, dv)
    print(f"\nnewton {newton}: " + "; ".join(report)
          + f"\nbranches seen: {seen.tolist()} (tensile-line 3/2 reports: {flips}); "
          f"LAMMPS {t_lammps:.1f} s, reference {t_ref:.1f} s")
    assert np.all(seen[1:] > 0)
