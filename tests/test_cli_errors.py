"""Bad command-line values: one line ``mesocontact <cmd>: error: ...`` naming the
option, exit code 2, no traceback; an error LAMMPS raises: one line, exit code 1.

Every case here fails before any simulation runs, so the file takes seconds.
"""

import dataclasses
import math
import os
import subprocess
import sys

import pytest

from conftest import REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_RADIUS
from mesocontact import cli
from mesocontact.cli.common import guarded

CSV = os.path.join(os.path.dirname(__file__), os.pardir, "examples", "restitution_data.csv")


def run_cli(argv, capsys):
    """(exit code, stdout, stderr) of the CLI run in-process; argparse's usage
    errors exit through SystemExit, which is their exit code."""
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err


def _fill(argv, tmp_path):
    """{file}: an existing regular file; {dir}: an existing directory; {missing}: a
    directory that does not exist."""
    afile = tmp_path / "afile"
    afile.write_text("not a directory\n")
    names = dict(file=str(afile), dir=str(tmp_path), missing=str(tmp_path / "no" / "such"))
    return [a.format(**names) for a in argv]


BAD = [
    # (argv, the option the message must name)
    (["demo", "--points", "0"], "--points"),
    (["demo", "--points", "-2"], "--points"),
    (["sweep", "--points", "-3"], "--points"),
    (["sweep", "--engine", "exact", "--points", "0"], "--points"),
    (["substrate", "--points", "0"], "--points"),
    (["demo", "--engine", "reference", "--chi-min", "5", "--chi-max", "1", "--points", "3"],
     "--chi-min"),
    (["substrate", "--engine", "exact", "--vmin", "2", "--vmax", "1"], "--vmin"),
    (["sweep", "--engine", "exact", "--chi", "5", "1"], "--chi"),
    (["impact", "--velocity", "0.1", "--adhesion", "jumpin", "abc", "kc"], "--adhesion"),
    (["figures", "--only", "abc"], "--only"),
    (["figures", "--only", "12-5"], "--only"),
    (["figures", "--only", ","], "--only"),
    (["figures", "--only", "5-"], "--only"),
    (["crosscheck", "--scene", "impact", "--chi", "-1", "--steps", "20"], "--chi"),
    (["crosscheck", "--scene", "impact", "--chi", "0", "--steps", "20"], "--chi"),
    (["crosscheck", "--tol", "-1"], "--tol"),
    (["crosscheck", "--tol", "nan"], "--tol"),
    (["crosscheck", "--tol-free=-1"], "--tol-free"),
    (["crosscheck", "--agitation=-1"], "--agitation"),
    (["crosscheck", "--agitation=nan"], "--agitation"),
    (["crosscheck", "--seed=-1"], "--seed"),
    (["crosscheck", "--dt-factor", "0"], "--dt-factor"),
    (["crosscheck", "--steps", "0"], "--steps"),
    (["crosscheck", "--scene", "impact", "--keep", "{file}"], "--keep"),
    (["convergence", "--max-n", "-5", "--quick"], "--max-n"),
    (["convergence", "--max-n", "5", "--quick"], "--max-n"),
    (["convergence", "--engines", "foo", "--quick"], "--engines"),
    (["convergence", "--quick", "--plot", "--out", "{missing}/c.png"], "--out"),
    (["impact", "--velocity", "0.1", "--engine", "exact", "--plot", "--outdir", "{file}"],
     "--outdir"),
    (["impact", "--velocity", "0.1", "--engine", "exact", "--plot", "--output", "{dir}"],
     "--output"),
    (["demo", "--engine", "exact", "--points", "3", "--outdir", "{file}"], "--outdir"),
    (["die", "--n", "8", "--log", "{missing}/log.lammps"], "--log"),
    (["pack", "--n", "8", "--log", "{missing}/log.lammps"], "--log"),
    (["compact", "--n", "8", "--log", "{missing}/log.lammps"], "--log"),
    (["die", "--n", "8", "--plot", "--outdir", "{file}"], "--outdir"),
    (["pack", "--n", "8", "--plot", "--outdir", "{file}"], "--outdir"),
    (["die", "--n", "8", "--target", "1e12", "--speed", "100"], "--speed"),
    (["calibrate", CSV, "--radius", "1.1e-3", "--density", "2000", "--k1", "100",
      "--adhesion", "jumpin", "1e-7", "kc"], "--adhesion"),
    (["calibrate", CSV, "--radius", "1.1e-3", "--density", "2000", "--k1", "100",
      "--adhesion", "jumpin", "x", "100"], "--adhesion"),
    (["calibrate", CSV, "--radius", "1.1e-3", "--density", "2000", "--k1", "100",
      "--plot", "--outdir", "{file}"], "--outdir"),
]


@pytest.mark.parametrize("argv, option", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_value_is_a_usage_error_naming_the_option(argv, option, tmp_path, capsys):
    argv = _fill(argv, tmp_path)
    code, out, err = run_cli(argv, capsys)
    assert code == 2, (out, err)
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"mesocontact {argv[0]}: error: ")
    assert option in last
    assert "wrote" not in out          # refused before anything ran or was written


def test_a_bad_value_in_a_real_process_has_no_traceback(tmp_path):
    """The installed entry point (python -m mesocontact), not only cli.main."""
    r = subprocess.run([sys.executable, "-m", "mesocontact", "die", "--n", "8", "--log",
                        str(tmp_path / "no" / "log.lammps")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"mesocontact die: error: --log: cannot write '{tmp_path / 'no' / 'log.lammps'}': "
        f"directory '{tmp_path / 'no'}' does not exist"]


def test_die_speed_limit_is_0_05_a0_sqrt_kp_over_m0(capsys):
    """The die's grains (a0 = 1.1 mm, 2000 kg/m^3, kp = 500 N/m): v_max = 0.05 a0
    sqrt(kp/m0) = 0.368 m/s; just above it is refused with the limit in the message."""
    assert REFERENCE_RADIUS == 1.1e-3 and REFERENCE_DENSITY == 2000.0
    vmax = 0.05 * REFERENCE_RADIUS * math.sqrt(500.0 / REFERENCE_MASS)
    code, _, err = run_cli(["die", "--n", "8", "--speed", f"{1.01 * vmax:.6g}"], capsys)
    assert code == 2 and f"{vmax:.3g} m/s" in err and "--speed" in err


def test_lammps_error_is_one_line_with_exit_code_1(capsys):
    """A command LAMMPS refuses raises the lammps module's plain Exception ("ERROR: ...");
    guarded turns it into one line and exit code 1 (not a usage error)."""
    from lammps import lammps

    def broken(args):
        lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        try:
            lmp.command("not_a_lammps_command 1 2 3")
        finally:
            lmp.close()

    code = guarded(broken)(dataclasses.make_dataclass("A", [("command", str)])("die"))
    err = capsys.readouterr().err
    assert code == 1
    assert err.count("\n") == 1
    assert err.startswith("mesocontact die: LAMMPS error: ERROR") and "not_a_lammps_command" in err


def test_other_exceptions_are_not_hidden():
    """guarded is not a catch-all: a programming error still raises."""
    def bug(args):
        raise KeyError("x")

    with pytest.raises(KeyError):
        guarded(bug)(dataclasses.make_dataclass("A", [("command", str)])("demo"))


# ------------------------------------------------------------- what now works
def test_demo_with_the_exact_engine_prints_no_time_step(tmp_path, capsys):
    code, out, err = run_cli(["demo", "--engine", "exact", "--points", "3", "--quiet",
                              "--outdir", str(tmp_path)], capsys)
    assert code == 0, err
    assert "engine exact" in out and "dt =" not in out
    assert (tmp_path / "restitution.png").exists()


def test_adhesion_kca_kc_means_kca_equals_kc(capsys):
    """impact: KCA 'kc' gives the same collision as KCA = kc (100 N/m, the default)."""
    base = ["impact", "--velocity", "0.05", "--engine", "exact", "--json",
            "--adhesion", "jumpin", "1e-5"]
    results = []
    for kca in ("kc", "100"):
        code, out, err = run_cli(base + [kca], capsys)
        assert code == 0, err
        results.append(out.strip().splitlines()[-1])
    assert results[0] == results[1]


def test_figure_output_in_a_new_subdirectory_is_written(tmp_path, capsys):
    code, out, err = run_cli(["impact", "--velocity", "0.1", "--engine", "exact", "--plot",
                              "--outdir", str(tmp_path), "--output", "sub/x.png"], capsys)
    assert code == 0, err
    assert (tmp_path / "sub" / "x.png").stat().st_size > 0


def test_crosscheck_with_nothing_compared_does_not_pass():
    """Two grains moving apart never interact: every force difference is 0 - 0, so
    the check proves nothing and must fail; the same pair approaching passes."""
    from mesocontact.scenes.crosschecks import crosscheck as cc
    from mesocontact.scenes.crosschecks.crosscheck_scenes import impact_scene

    toward = impact_scene(2.0, adhesion="none")
    apart = dataclasses.replace(toward, v=-toward.v)
    rep = cc.crosscheck(apart, steps=20)
    assert int(rep.contacts.sum()) == 0 and rep.pairs_compared == 0
    assert not rep.passed and "nothing was compared" in rep.failures[0]
    assert cc.format_report(rep).splitlines()[-2] == "FAILED"
    met = cc.crosscheck(toward, steps=20)
    assert met.passed and int(met.contacts.sum()) > 0
