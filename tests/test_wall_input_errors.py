"""Bad input to fix wall/gran/luding is a LAMMPS ERROR that starts with the command's
name and names the parameter, the value and the rule (docs/model.md sec. 2):
never a crash, a NaN or a silent clamp.  Coefficient errors are pair_coeff's,
word for word.
"""

import re

import pytest

from lammps_helpers import FIX, LAW, header, lammps_error
from mesocontact.engines.lammps import open_lammps


WALL = f"fix w all wall/gran/luding {LAW}"


STYLES = "xplane, yplane, zplane, zcylinder, region or mesh"


PLANE_R = "region r plane 0 0 0 0 0 1\n"


BAD_ARGUMENTS = [   # id, commands, pieces the first line of the error must hold
    # the wall style
    ("unknown style", f"{WALL} wplane 0 NULL", ["wplane", STYLES]),
    ("no style", f"{WALL}", ["no wall style", STYLES]),
    ("missing region", f"{WALL} region nothere", ["region 'nothere' does not exist"]),
    ("region without ID", f"{WALL} region", ["region needs a region ID"]),
    ("one position", f"{WALL} zplane 0", ["zplane needs two positions"]),
    ("bad position", f"{WALL} zplane abc NULL",
     ["zplane lo", "'abc'", "a number, NULL or v_name"]),
    ("lo > hi", f"{WALL} zplane 0.005 0.001", ["zplane lo (0.005) must be < hi (0.001)"]),
    ("lo == hi", f"{WALL} zplane 0.001 0.001", ["zplane lo (0.001) must be < hi (0.001)"]),
    ("both NULL", f"{WALL} yplane NULL NULL", ["yplane lo and hi are both NULL"]),
    ("negative radius", f"{WALL} zcylinder -0.01", ["zcylinder radius (-0.01) must be > 0"]),
    ("zero radius", f"{WALL} zcylinder 0", ["zcylinder radius (0) must be > 0"]),
    ("no radius", f"{WALL} zcylinder", ["zcylinder needs its radius"]),
    ("radius below grain", f"{WALL} zcylinder 0.001\nrun 0",
     ["zcylinder radius (0.001)", "exceed the largest grain radius (0.0011)"]),
    ("radius equal grain", f"{WALL} zcylinder 0.0011\nrun 0",
     ["zcylinder radius (0.0011)", "exceed the largest grain radius (0.0011)"]),
    # keywords after the wall
    ("unknown keyword", f"{WALL} zplane 0 NULL frobnicate", ["unknown keyword 'frobnicate'"]),
    ("wiggle and shear", f"{WALL} zplane 0 NULL wiggle z 1e-4 0.01 shear x 0.1",
     ["wiggle or shear, not both"]),
    ("shear along normal", f"{WALL} zplane 0 NULL shear z 0.1", ["shear", "z is its normal"]),
    ("bad wiggle dim", f"{WALL} zplane 0 NULL wiggle q 1e-4 0.01",
     ["wiggle direction must be x, y or z", "'q'"]),
    ("zero period", f"{WALL} zplane 0 NULL wiggle z 1e-4 0", ["wiggle period (0) must be > 0"]),
    ("short wiggle", f"{WALL} zplane 0 NULL wiggle z 1e-4", ["wiggle needs dim amplitude period"]),
    ("short shear", f"{WALL} zplane 0 NULL shear x", ["shear needs dim vshear"]),
    ("cylinder wiggle x", f"{WALL} zcylinder 0.005 wiggle x 1e-4 0.01",
     ["zcylinder", "only wiggle along z"]),
    ("region wiggle", PLANE_R + f"{WALL} region r wiggle z 1e-4 0.01",
     ["region wall moves with the region", "not with wiggle or shear"]),
    ("region shear", PLANE_R + f"{WALL} region r shear x 0.1",
     ["region wall moves with the region", "not with wiggle or shear"]),
    # variables: checked at init
    ("unknown variable", f"{WALL} zplane v_nothere NULL\nrun 0",
     ["variable 'nothere' does not exist"]),
    ("atom variable", f"variable s atom x\n{WALL} zplane v_s NULL\nrun 0",
     ["variable 's' must be equal-style"]),
    ("variable lo > hi",
     f"variable lo equal 0.005\nvariable hi equal 0.001\n{WALL} zplane v_lo v_hi\nrun 0",
     ["lo (0.005)", "hi (0.001)"]),
]


@pytest.mark.parametrize("commands, expected", [c[1:] for c in BAD_ARGUMENTS],
                         ids=[c[0] for c in BAD_ARGUMENTS])
def test_bad_fix_arguments_are_errors_naming_parameter_value_and_rule(commands, expected):
    """Every bad argument is a LAMMPS ERROR that starts with the command's name
    and names the parameter, the value and the rule (never a crash, a NaN or
    a silent clamp; docs/model.md sec. 2)."""
    message = lammps_error(commands)
    assert FIX in message, message
    for piece in expected:
        assert piece in message, (piece, message)


def test_plane_wall_in_a_periodic_dimension_is_an_error():
    preamble = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01), boundary="p p f")
    for style in ("xplane -0.005 0.005", "yplane NULL 0.005"):
        message = lammps_error(f"{WALL} {style}", preamble)
        assert FIX in message and "periodic" in message and style[0] in message, message
    message = lammps_error(f"{WALL} zcylinder 0.005", preamble)
    assert FIX in message and "periodic" in message
    # a zplane in the non-periodic z is fine
    lmp = open_lammps()
    try:
        lmp.commands_string(preamble + f"{WALL} zplane -0.005 0.005\nrun 0\n")
    finally:
        lmp.close()


def test_atom_style_without_radius_is_an_error():
    preamble = "\n".join(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                          "create_box 1 box", "create_atoms 1 single 0.5 0.5 0.5", "mass 1 1",
                          ""])
    message = lammps_error(f"{WALL} zplane 0 NULL", preamble)
    assert FIX in message and "radius" in message and "atom_style sphere" in message, message


@pytest.mark.parametrize("words, fragment", [
    ("100 50 100 0.05", "kp (50) must be >= k1 (100)"),
    ("0 500 100 0.05", "k1 (0) must be > 0"),
    ("100 500 -1 0.05", "kc (-1) must be >= 0"),
    ("100 500 100 0", "phi_f (0) must be in (0, 1]"),
    ("100 500 100 1.5", "phi_f (1.5) must be in (0, 1]"),
    ("100 500 100 0.05 frobnicate 1", "unknown keyword 'frobnicate'"),
    ("100 500 100 0.05 damping -0.1", "damping gamma_n (-0.1) must be >= 0"),
    ("100 500 100 0.05 adhesion jumpin 1e-6 0", "adhesion kca (0) must be > 0"),
    ("100 500 100 0.05 adhesion sticky 1 1", "unknown adhesion mode 'sticky'"),
    ("100 500 100 0.05 unloading cubic", "unknown unloading rule 'cubic'"),
    ("100 500 100 0.05 tangential 0 0.5 0", "tangential kt (0) must be > 0"),
    ("100 500 100 0.05 damping 1 damping 2", "'damping' given twice"),
    ("100 abc 100 0.05", "kp must be a number, got 'abc'"),
])
def test_bad_coefficients_give_the_pair_coeff_message_under_the_fix_name(words, fragment):
    """The fix reads its coefficient words with pair_coeff's parser and rules
    (docs/model.md sec. 2): the message is pair_coeff's, word for word, with
    'fix wall/gran/luding' in place of 'pair_coeff gran/luding'."""
    fix_msg = lammps_error(f"fix w all wall/gran/luding {words} zplane 0 NULL")
    pair_msg = lammps_error(f"pair_style gran/luding\npair_coeff * * {words}")
    assert fragment in fix_msg and fragment in pair_msg, (fix_msg, pair_msg)

    def core(msg, name):
        text = msg.split(name + ": ", 1)[1]
        return re.sub(r"\s*\(src/[^)]*\)\s*$", "", text.split("\n")[0])
    assert core(fix_msg, FIX) == core(pair_msg, "pair_coeff gran/luding")


def test_a_grain_of_zero_radius_in_the_group_is_an_error():
    """a12 = 0 has no contact geometry (the law would divide by it): refused at
    init, as by the pair style."""
    message = lammps_error(f"set atom 1 diameter 0\n{WALL} zplane -0.005 NULL\n"
                           "fix 1 all nve/sphere\nrun 0")
    assert FIX in message and "radius > 0" in message and "found 0" in message, message


def test_run_style_respa_is_an_error():
    """The wall force is applied once per step (post_force): under rRESPA it
    would be applied at the outer level only, so the fix refuses it."""
    message = lammps_error(f"{WALL} zplane -0.005 NULL\nfix 1 all nve/sphere\n"
                           "run_style respa 2 2\nrun 0")
    assert FIX in message and "respa" in message and "verlet" in message, message
