"""fix wall/gran/luding ... mesh FILE: files, bad input, restarts and ranks.

* a missing, unreadable, empty or malformed file, non-finite coordinates and wrong
  ``scale``/``move`` arguments are LAMMPS errors naming the file or the keyword;
  triangles without area are left out with one warning that counts them;
* the per-grain, per-contact wall history goes into restart files: a restart in
  the middle of mesh contacts continues exactly, and one with another mesh starts
  the history fresh with a warning;
* 1 and 2 MPI ranks give the same trajectories (the mesh is whole on every rank,
  the history travels with the grain).
"""

import numpy as np
import pytest

from lammps_helpers import (
    A, LAW, M, dump_state, grain, header, lammps_error, read_state, run_lammps)
from mesocontact.meshes import box, drum, grid_square, write_stl

WALL = f"fix w all wall/gran/luding {LAW} mesh"
G = 9.81


@pytest.fixture
def files(tmp_path):
    """A good square, an empty file, a malformed one, NaN/inf coordinates (ASCII and
    binary), a mesh whose triangles all lack area, and one with two such among 32."""
    good = write_stl(tmp_path / "good.stl", grid_square(-0.005, 0.005, -0.005, 0.005, 4))
    (tmp_path / "empty.stl").write_text("")
    (tmp_path / "junk.stl").write_text("this is not an STL file\n")
    (tmp_path / "short.stl").write_text("solid s\nfacet normal 0 0 1\nouter loop\n"
                                        "vertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n")
    (tmp_path / "word.stl").write_text("solid s\nfacet normal 0 0 1\nouter loop\n"
                                       "vertex 0 0 0\nvertex 1 zero 0\nvertex 0 1 0\n"
                                       "endloop\nendfacet\nendsolid s\n")
    text = good.read_text() if hasattr(good, "read_text") else open(good).read()
    (tmp_path / "nan.stl").write_text(text.replace("vertex 0.005 ", "vertex nan ", 1))
    (tmp_path / "inf.stl").write_text(text.replace("vertex 0.005 ", "vertex inf ", 1))
    t = grid_square(-0.005, 0.005, -0.005, 0.005, 4)
    t[3, 1, 2] = np.inf
    write_stl(tmp_path / "inf_binary.stl", np.nan_to_num(t, posinf=1.0), binary=True)
    raw = bytearray((tmp_path / "inf_binary.stl").read_bytes())
    # the third corner's z of facet 4 (record 3): header 84 + 50*3 + 12 (normal) + 2*12 + 8
    raw[84 + 50 * 3 + 12 + 12 + 8: 84 + 50 * 3 + 12 + 12 + 12] = np.float32(np.inf).tobytes()
    (tmp_path / "inf_binary.stl").write_bytes(bytes(raw))
    flat = np.zeros((3, 3, 3))
    flat[:, 1, 0] = 1e-3                 # two corners coincide, or all on one line
    flat[:, 2, 0] = 2e-3
    write_stl(tmp_path / "degenerate.stl", flat)
    some = np.concatenate([t.copy(), flat[:2]])
    some[3, 1, 2] = 0.0
    write_stl(tmp_path / "some_degenerate.stl", some)
    return tmp_path


BAD = [   # id, words after "mesh", pieces of the error's first line
    ("no file", "", ["mesh needs an STL file name"]),
    ("missing", "{d}/nothere.stl", ["nothere.stl", "cannot be opened", "No such file"]),
    ("directory", "{d}", ["cannot be"]),
    ("empty", "{d}/empty.stl", ["empty.stl", "is empty"]),
    ("junk", "{d}/junk.stl", ["junk.stl", "neither ASCII STL", "binary STL"]),
    ("two corners", "{d}/short.stl", ["short.stl", "facet 1 has 2 vertices, not 3"]),
    ("a word", "{d}/word.stl", ["word.stl", "'zero' after 'vertex' is not a number"]),
    ("nan", "{d}/nan.stl", ["nan.stl", "not a finite number"]),
    ("inf", "{d}/inf.stl", ["inf.stl", "not a finite number"]),
    ("inf binary", "{d}/inf_binary.stl", ["inf_binary.stl", "facet 4", "not a finite"]),
    ("no area", "{d}/degenerate.stl", ["degenerate.stl", "no triangle with an area",
                                        "3 facets"]),
    ("scale zero", "{d}/good.stl scale 0", ["mesh scale (0) must be > 0"]),
    ("scale word", "{d}/good.stl scale big", ["mesh scale must be a number, got 'big'"]),
    ("move what", "{d}/good.stl move spin 1", ["mesh move must be 'linear", "got 'spin'"]),
    ("move short", "{d}/good.stl move linear 1 2", ["move linear needs VX VY VZ"]),
    ("move word", "{d}/good.stl move linear 1 x 2", ["move linear VY must be a number"]),
    ("rotate short", "{d}/good.stl move rotate 0 0 0 0 0 1",
     ["move rotate needs PX PY PZ AX AY AZ PERIOD"]),
    ("zero axis", "{d}/good.stl move rotate 0 0 0 0 0 0 1", ["axis (0 0 0) must not be zero"]),
    ("period", "{d}/good.stl move rotate 0 0 0 0 0 1 -2", ["PERIOD (-2) must be > 0"]),
    ("two moves", "{d}/good.stl move linear 0 0 1 move linear 1 0 0",
     ["mesh takes one move keyword"]),
    ("wiggle", "{d}/good.stl wiggle z 1e-4 1", ["a mesh wall moves with 'move linear'"]),
]


@pytest.mark.parametrize("words, expected", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_mesh_input_is_an_error_naming_the_file_or_keyword(files, words, expected):
    """Each error is one LAMMPS ERROR beginning with the command's name and naming the
    file or keyword and what is wrong (never a crash or a wall of NaNs)."""
    message = lammps_error(f"{WALL} {words.format(d=files)}")
    assert "fix wall/gran/luding:" in message, message
    for piece in expected:
        assert piece in message, message


def test_degenerate_triangles_are_left_out_with_one_counting_warning(files):
    """34 facets of which 2 have no area: the fix runs on the 32 others and warns
    once, counting them; a grain on the square still rests at its static overlap
    m g / k1 (the 32 triangles are a plane)."""
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
    text += grain(1, (1e-3, 1e-3, A - M * G / 100.0))
    text += ("fix 1 all nve/sphere\nfix g all gravity 9.81 vector 0 0 -1\n"
             f"{WALL} {files}/some_degenerate.stl\ntimestep 1e-6\n"
             "thermo_style custom step f_w[3] f_w[7]\nthermo_modify norm no\nthermo 100\n"
             "run 200\n")
    (files / "in.deg").write_text(text)
    out = run_lammps(["-in", "in.deg"], files)
    warnings = [line for line in out.splitlines() if "WARNING: fix wall/gran/luding" in line]
    assert len(warnings) == 1, warnings
    assert "2 of its 34 facets have no area and are left out" in warnings[0]
    last = out.split("Loop time")[0].strip().splitlines()[-1].split()
    assert abs(float(last[1]) + M * G) <= 1e-3 * M * G and float(last[2]) == 1.0


RESTART_LAW = f"{LAW} damping 2e-3 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3 " \
              "rolling 80 0.1 1e-4 twisting 80 0.1 1e-4"


def drum_scene(tmp_path, nside=5):
    """A drum (radius 8a, 32 facets, two lifters) turning about y, with 60 sticky
    frictional grains in it (pair gran/luding), some in its corners; written as
    data files by the caller's inputs."""
    write_stl(tmp_path / "drum.stl", drum(8 * A, 6 * A, 32, lifters=2, lifter_height=1.5 * A,
                                          lifter_width=A))
    write_stl(tmp_path / "other.stl", drum(8 * A, 6 * A, 31, lifters=2,
                                           lifter_height=1.5 * A, lifter_width=A))
    rng = np.random.default_rng(7)
    text = header((-0.01, 0.01, -0.001, 0.008, -0.01, 0.01))
    k = 0
    for i in range(nside):
        for j in range(4):
            for m in range(3):
                k += 1
                x = (-3.5 * A + 1.9 * A * i, 1.1 * A + 1.9 * A * m, -6.0 * A + 1.9 * A * j)
                text += grain(k, tuple(np.array(x) + rng.uniform(-0.05, 0.05, 3) * A),
                              tuple(rng.normal(0, 0.05, 3)), tuple(rng.normal(0, 20, 3)))
    return text


FIXES = f"""\
comm_modify vel yes
neighbor 3e-4 bin
pair_style gran/luding
pair_coeff * * {RESTART_LAW}
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix {{p}}w all wall/gran/luding {RESTART_LAW} mesh {{mesh}} move rotate 0 0 0 0 1 0 0.5 contacts
"""


def test_restart_in_the_middle_of_mesh_contacts_continues_exactly(tmp_path):
    """``run N; write_restart`` then a fresh ``lmp`` that reads it and defines the fix
    again with the same ID and mesh continues exactly what ``run N; run M`` does
    (each run's setup evaluates the forces again, so the split run is the
    reference): the history of each grain's contacts (dmax, touched, the three
    springs and the contact's normal in the mesh's frame) and the drum's phase are
    in the file.  Bitwise (tolerance 1e-15 of the scale).  Controls: the fix under
    another ID (no history) must differ by more than 1e-6 of the scale; the fix
    with another mesh (31 facets) warns that the history starts fresh."""
    scene = drum_scene(tmp_path)
    n, m = 1500, 1500
    state = dump_state("{}")
    fixes = FIXES.replace("{mesh}", "drum.stl")
    (tmp_path / "in.split").write_text(scene + fixes.format(p="") + f"timestep 2e-6\nrun {n}\n"
                                       f"run {m}\n" + state.format("final.split"))
    (tmp_path / "in.write").write_text(scene + fixes.format(p="") + f"timestep 2e-6\nrun {n}\n"
                                       "write_restart mesh.restart\n"
                                       "write_dump all custom contacts.write id f_w[*]\n")
    for p, mesh, tag in (("", "drum.stl", "read"), ("x", "drum.stl", "control"),
                         ("", "other.stl", "other")):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart mesh.restart\n"
            + FIXES.replace("{mesh}", mesh).format(p=p) + f"run {m}\n"
            + state.format(f"final.{tag}"))
    outs = {tag: run_lammps(["-in", f"in.{tag}"], tmp_path)
            for tag in ("split", "write", "read", "control", "other")}
    split, read, control = (read_state(tmp_path / f"final.{t}")
                            for t in ("split", "read", "control"))
    scale = np.array([1.0] + [A] * 3 + [0.1] * 3 + [30.0] * 3)
    d_read = np.abs((read - split) / scale).max()
    d_control = np.abs((control - split) / scale).max()
    touching = np.loadtxt(tmp_path / "contacts.write", skiprows=9)[:, 4]
    print(f"\nmesh restart vs split run: {d_read:.3g} of the scale (control {d_control:.3g}); "
          f"grains touching the drum at the restart: {np.count_nonzero(touching > 0)}")
    assert np.count_nonzero(touching > 0) >= 10
    assert d_read <= 1e-15
    assert d_control > 1e-6
    assert "belongs to another mesh" in outs["other"]
    assert "starts fresh" in outs["other"]
    assert "another mesh" not in outs["read"]


@pytest.mark.mpi
def test_one_and_two_ranks_agree_on_a_turning_drum(tmp_path):
    """The drum scene on 1 and 2 ranks (``processors 2 1 1``: grains cross the rank
    boundary at x = 0 as the drum turns, carrying their mesh history): positions
    after 3000 steps agree to round-off.  Measured: 1.3e-13 a (a grain's mesh
    contacts are computed on its own rank in the same order; the pair forces are
    summed in another order, and the differences grow in the flow).  Tolerance
    1e-12 a."""
    scene = drum_scene(tmp_path)
    fixes = FIXES.replace("{mesh}", "drum.stl").format(p="")
    for np_, tag in ((1, "one"), (2, "two")):
        (tmp_path / f"in.{tag}").write_text(
            scene.replace("create_box", f"processors {np_} 1 1\ncreate_box", 1) + fixes
            + "timestep 2e-6\nrun 3000\n" + dump_state(f"final.{tag}"))
        out = run_lammps(["-in", f"in.{tag}"], tmp_path, nproc=np_)
        if np_ == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
    one, two = (read_state(tmp_path / f"final.{t}") for t in ("one", "two"))
    d = np.abs(one[:, 1:4] - two[:, 1:4]).max() / A
    print(f"\n1 vs 2 ranks: positions differ by {d:.3g} a")
    assert d <= 1e-12
