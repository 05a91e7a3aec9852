"""Bad input to pair_style gran/luding is a LAMMPS ERROR that names the
command, the parameter, the value and the rule (docs/model.md sec. 2) - never a
crash, a NaN or a silent clamp."""

import pytest

from mesocontact.engines.lammps import open_lammps

BOX = """units si
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block -0.01 0.01 -0.01 0.01 -0.01 0.01
create_box 2 box
create_atoms 1 single 0 0 0 units box
create_atoms 2 single 0.0021 0 0 units box
set atom * diameter 0.002
set atom * density 2000
pair_style gran/luding
"""


def lammps_error(commands, preamble=BOX):
    lmp = open_lammps()
    try:
        lmp.commands_string(preamble)
        with pytest.raises(Exception) as err:
            lmp.commands_string(commands)
        return str(err.value)
    finally:
        lmp.close()


@pytest.mark.parametrize("args, expected", [
    ("100 50 100 0.05", ["kp (50)", "k1 (100)", ">="]),
    ("0 500 100 0.05", ["k1 (0)", "> 0"]),
    ("-1 500 100 0.05", ["k1 (-1)", "> 0"]),
    ("100 500 -1 0.05", ["kc (-1)", ">= 0"]),
    ("100 500 100 0", ["phi_f (0)", "(0, 1]"]),
    ("100 500 100 1.5", ["phi_f (1.5)", "(0, 1]"]),
    ("100 500 100 0.05 damping -0.1", ["damping gamma_n (-0.1)", ">= 0"]),
    ("100 500 100 0.05 adhesion reversible -1e-6 100", ["fa (-1e-06)", ">= 0"]),
    ("100 500 100 0.05 adhesion jumpin 1e-6 0", ["kca (0)", "> 0"]),
    ("100 500 100 0.05 adhesion reversible 1e-6 -5", ["kca (-5)", "> 0"]),
    ("100 500 100", ["expected the four numbers k1 kp kc phi_f", "got 3"]),
    ("100 500", ["expected the four numbers", "got 2"]),
    ("100 abc 100 0.05", ["kp must be a number", "'abc'"]),
    ("100 500 100 0.05 damping", ["'damping' needs one number"]),
    ("100 500 100 0.05 damping x", ["damping gamma_n must be a number", "'x'"]),
    ("100 500 100 0.05 unloading cubic", ["unknown unloading rule 'cubic'", "linear or sqrt"]),
    ("100 500 100 0.05 unloading", ["'unloading' needs a rule"]),
    ("100 500 100 0.05 adhesion sticky 1 1", ["unknown adhesion mode 'sticky'"]),
    ("100 500 100 0.05 adhesion reversible 1e-6", ["needs two numbers, fa and kca"]),
    ("100 500 100 0.05 friction 1", ["unknown keyword 'friction'"]),
    ("100 500 100 0.05 damping 1 damping 2", ["'damping' given twice"]),
    ("100 500 100 0.05 tangential 0 0.5 0", ["tangential kt (0)", "> 0"]),
    ("100 500 100 0.05 tangential 1e3 -0.5 0", ["tangential mu (-0.5)", ">= 0"]),
    ("100 500 100 0.05 tangential 1e3 0.5 -1", ["tangential gamma_t (-1)", ">= 0"]),
    ("100 500 100 0.05 tangential 1e3 0.5", ["'tangential' needs three numbers"]),
])
def test_bad_pair_coeff_names_parameter_value_and_rule(args, expected):
    message = lammps_error(f"pair_coeff 1 1 {args}")
    assert "pair_coeff gran/luding" in message
    for piece in expected:
        assert piece in message, (piece, message)


def test_pair_style_takes_no_arguments():
    message = lammps_error("pair_style gran/luding 1.0")
    assert "takes no arguments" in message and "'1.0'" in message


def test_unmixable_modes_name_the_type_pair():
    message = lammps_error("pair_coeff 1 1 100 500 100 0.05 unloading sqrt\n"
                           "pair_coeff 2 2 100 500 100 0.05\nrun 0")
    assert "types 1 and 2" in message and "unloading" in message and "pair_coeff 1 2" in message
    message = lammps_error("pair_coeff 1 1 100 500 100 0.05 adhesion reversible 1e-6 100\n"
                           "pair_coeff 2 2 100 500 100 0.05\nrun 0")
    assert "types 1 and 2" in message and "adhesion" in message
    message = lammps_error("pair_coeff 1 1 100 500 100 0.05 tangential 1e3 0.5 0\n"
                           "pair_coeff 2 2 100 500 100 0.05\nrun 0")
    assert "types 1 and 2" in message and "tangential" in message


def test_missing_ghost_velocities_is_an_error():
    preamble = BOX.replace("comm_modify vel yes\n", "")
    message = lammps_error("pair_coeff * * 100 500 100 0.05\nrun 0", preamble)
    assert "comm_modify vel yes" in message


def test_point_particles_without_radius_are_an_error():
    preamble = """units si
atom_style atomic
region box block -1 1 -1 1 -1 1
create_box 1 box
create_atoms 1 single 0 0 0 units box
mass 1 1.0
pair_style gran/luding
pair_coeff * * 100 500 100 0.05
"""
    message = lammps_error("run 0", preamble)
    assert "radius and rmass" in message and "atom_style sphere" in message


def test_a_grain_of_zero_radius_is_an_error():
    """a12 = 0 has no contact geometry: refused at init, with the value found."""
    preamble = BOX.replace("set atom * diameter 0.002", "set atom * diameter 0.002\n"
                           "set atom 2 diameter 0")
    message = lammps_error("pair_coeff * * 100 500 100 0.05\nrun 0", preamble)
    assert "every grain needs a radius > 0" in message and "found 0" in message, message


def test_atoms_without_ids_are_an_error():
    preamble = BOX.replace("atom_modify map array\n", "atom_modify id no\n").replace(
        "set atom * ", "set type * ")
    message = lammps_error("pair_coeff * * 100 500 100 0.05\nrun 0", preamble)
    assert "atom IDs" in message
