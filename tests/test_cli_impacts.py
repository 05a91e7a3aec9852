"""The impact subcommands of the ``mesocontact`` command line (demo, impact, sweep,
figures, substrate) against independent sources: the paper's closed forms written
out literally here (eqs. 13, 20, 21a, 27, 28, 31, 35) and the exact event-driven
solver. LAMMPS runs through ``pair_style gran/luding``.

Tolerances: the time-stepping error of velocity Verlet at dt = t_c(kp)/100 is
O(dt^2), measured at about 1e-4 in e_n for the reference set; the brief's budget is
2e-3. Sticking impacts must give exactly e = 0.
"""

import json
import math
import os
import subprocess
import sys

import pytest

from mesocontact import cli

from conftest import REFERENCE_MR, REFERENCE_RADIUS, closed_form_en

SUBCOMMANDS = ("demo", "impact", "sweep", "figures", "substrate")
K1, KP, KC, PHI_F = 100.0, 500.0, 100.0, 0.05
ETA, BETA = (KP - K1) / K1, KC / K1
DELTA_P = KP / (KP - K1) * PHI_F * REFERENCE_RADIUS          # eq. 11, a12 = a
V_P = math.sqrt(K1 / REFERENCE_MR) * DELTA_P                  # eq. 13
CHI_C1 = (1 + math.sqrt(1 + 4 * BETA * (1 + BETA))) / (2 * BETA * ETA)          # eq. 31
CHI_C2 = math.sqrt(1 - 1 / (1 + ETA) + BETA * ETA**2 / ((1 + ETA) * (1 + BETA + ETA)))  # eq. 35


def run(argv, capsys):
    """Run the CLI in-process; return (exit code, stdout lines, the --json object)."""
    code = cli.main(argv)
    out = capsys.readouterr().out.splitlines()
    data = json.loads(out[-1]) if "--json" in argv else None
    return code, out, data


def test_demo_table_matches_eq27_28_and_writes_restitution_png(tmp_path, monkeypatch, capsys):
    """The README's demo: ~20 LAMMPS impacts over chi agree with eqs. 27/28 to 2e-3,
    and stick exactly inside [chi_c1, chi_c2] (eqs. 31, 35) (its run time: BENCHMARKS.md)."""
    monkeypatch.chdir(tmp_path)
    code, out, data = run(["demo", "--json", "--quiet"], capsys)
    assert code == 0
    assert (tmp_path / "restitution.png").stat().st_size > 10_000
    assert any("restitution.png" in line for line in out)
    table = data["table"]
    assert 15 <= len(table) <= 25
    chis = [row["chi"] for row in table]
    assert min(chis) <= 0.06 and max(chis) >= 9.0
    inside = [row for row in table if CHI_C1 <= row["chi"] <= CHI_C2]
    assert len(inside) >= 3
    for row in inside:
        assert row["e_lammps"] == 0.0
    for row in table:
        assert row["e_lammps"] == pytest.approx(closed_form_en(ETA, BETA, row["chi"]), abs=2e-3)
        assert row["e_theory"] == pytest.approx(closed_form_en(ETA, BETA, row["chi"]), abs=1e-12)
        assert row["diff"] == pytest.approx(row["e_lammps"] - row["e_theory"], abs=1e-15)
    assert data["max_abs_diff"] <= 2e-3


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_each_subcommand_has_help(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([sub, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert f"mesocontact {sub}" in text and "--json" in text


def test_mesocontact_command_lists_the_impact_subcommands():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(os.path.dirname(__file__), os.pardir, "pyinterface") \
        + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-m", "mesocontact", "--help"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for sub in SUBCOMMANDS:
        assert sub in out.stdout


def test_impact_json_agrees_with_eq27_and_eq21a(capsys):
    """chi = 0.34, reference set: e_n = 0.436436 (eq. 27), dmax = chi delta_p (eq. 21a)."""
    code, out, r = run(["impact", "--chi", "0.34", "--json", "--steps-per-tc", "100"], capsys)
    assert code == 0
    assert r["chi"] == pytest.approx(0.34, rel=1e-12)
    assert r["v_inf"] == pytest.approx(0.34 * V_P, rel=1e-12)
    assert r["e_n"] == pytest.approx(closed_form_en(ETA, BETA, 0.34), abs=2e-4)
    assert r["e"] == r["e_n"]  # no adhesion: eps_i = eps_o = 1 (eq. 16b)
    assert r["stuck"] is False
    assert r["dmax"] == pytest.approx(0.34 * DELTA_P, rel=1e-3)
    assert r["e_n_theory"] == pytest.approx(closed_form_en(ETA, BETA, 0.34), abs=1e-12)


def test_impact_by_velocity_with_the_exact_engine_is_eq28(capsys):
    """Above the plastic limit (chi = 2) the exact solver reproduces eq. 28 to round-off."""
    v = 2.0 * V_P
    code, out, r = run(["impact", "--velocity", repr(v), "--engine", "exact", "--json"], capsys)
    assert code == 0
    assert r["chi"] == pytest.approx(2.0, rel=1e-12)
    assert r["e"] == pytest.approx(closed_form_en(ETA, BETA, 2.0), abs=1e-9)


def test_impact_inside_the_window_sticks_and_plot_is_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, out, r = run(["impact", "--chi", "0.8", "--plot", "--json"], capsys)
    assert code == 0
    assert r["stuck"] is True and r["e"] == 0.0
    assert os.path.getsize(r["figure"]) > 10_000


def test_impact_bad_parameter_is_a_message_not_a_traceback(capsys):
    code = cli.main(["impact", "100", "50", "100", "0.05", "--chi", "0.3"])
    assert code == 2
    assert "kp" in capsys.readouterr().err


def test_sweep_points_follow_eq27_28(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, out, data = run(["sweep", "--chi", "0.1", "3", "--points", "5", "--json", "--quiet"],
                          capsys)
    assert code == 0
    assert (tmp_path / "sweep.png").exists()
    for row in data["table"]:
        assert row["e_n"] == pytest.approx(closed_form_en(ETA, BETA, row["chi"]), abs=2e-3)


def test_figures_quick_fig10_sticking_overlap_matches_eq33(tmp_path, monkeypatch, capsys):
    """delta_c/delta_p = chi |e_n| / sqrt(beta) (eqs. 33, 37), |e_n|^2 = -e_n^2 of eq. 27/28."""
    monkeypatch.chdir(tmp_path)
    code, out, data = run(["figures", "--only", "10", "--quick", "--json", "--quiet"], capsys)
    assert code == 0
    fig = data["figures"]["10"]
    assert os.path.basename(fig["figure"]) == "fig10.png" and os.path.exists(fig["figure"])
    # O(dt^2) at t_c(kp)/100, plus the interpolation of the turning point
    assert fig["checks"]["max |delta_c lammps - eqs. 33/37| / delta_p"] < 1e-3
    # eq. 38: the largest delta_c is at chi = 1; the quick points lie below it
    top = math.sqrt((BETA * ETA**2 - ETA - BETA - 1) / (BETA * (1 + ETA) * (1 + ETA + BETA)))
    assert fig["checks"]["eq. 38 delta_c^max/delta_p"] == pytest.approx(top, rel=1e-12)
    assert fig["checks"]["max of lammps points"] <= top + 1e-3


def test_substrate_shows_both_sticking_regimes(tmp_path, monkeypatch, capsys):
    """A grain on a frozen grain 50x larger (mr = m1): deposited below v_f^a (eq. 20) and
    inside [chi_c1, chi_c2] v_p (eqs. 13, 31, 35), rebound in between and above."""
    monkeypatch.chdir(tmp_path)
    code, out, data = run(["substrate", "--points", "12", "--steps-per-tc", "100", "--json",
                           "--quiet"], capsys)
    assert code == 0
    assert (tmp_path / "substrate.png").exists()
    m1 = 2 * REFERENCE_MR
    a12 = 2 * REFERENCE_RADIUS * 50 / 51
    v_fa = 5e-7 / math.sqrt(m1 * KC)                                # eq. 20, kca = kc
    v_p = math.sqrt(K1 / m1) * KP / (KP - K1) * PHI_F * a12         # eq. 13
    assert data["v_fa"] == pytest.approx(v_fa, rel=1e-12)
    assert data["v_window"] == pytest.approx([CHI_C1 * v_p, CHI_C2 * v_p], rel=1e-12)
    assert data["both_regimes"] is True
    assert sorted(data["regime_kinds"]) == ["adhesion", "plastic window"]
    # the checks below see samples in each regime (not only the CLI's own verdict)
    speeds = [row["velocity"] for row in data["table"]]
    assert any(v < 0.9 * v_fa for v in speeds)
    assert any(CHI_C1 * v_p * 1.02 < v < CHI_C2 * v_p * 0.98 for v in speeds)
    assert any(1.5 * v_fa < v < 0.98 * CHI_C1 * v_p or v > 1.02 * CHI_C2 * v_p for v in speeds)
    for row in data["table"]:
        v = row["velocity"]
        if v < 0.9 * v_fa or CHI_C1 * v_p * 1.02 < v < CHI_C2 * v_p * 0.98:
            assert row["stuck"], row
        if 1.5 * v_fa < v < 0.98 * CHI_C1 * v_p or v > 1.02 * CHI_C2 * v_p:
            assert not row["stuck"], row
            # rebounds agree with the exact solver (fa acting inside the contact too)
            assert row["e"] == pytest.approx(row["e_exact"], abs=2e-3)
