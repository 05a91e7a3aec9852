"""LAMMPS ``pair_style gran/luding`` against the NumPy reference engine, step by step
(mesocontact.scenes.crosschecks.crosscheck; docs/model.md secs. 3, 4, 8).

Mode (a), synchronised: at every step the reference evaluates the state LAMMPS's
force evaluation saw (x_{n+1}, v_{n+1/2} = v_n + dt/2 f_n/m, LAMMPS's history
after step n) and must reproduce LAMMPS's forces and new history dmax to
round-off.  Mode (b), free-running: both integrate alone from one initial state.

With friction the torques are compared too (half-step omega rebuilt as fix
nve/sphere forms it).  Tolerances: forces 1e-10 of the step's largest pair force (round-off is
measured at 1e-16 to 1e-13, see the crosscheck module docstring); dmax 1e-10
delta_p (measured <= 3e-13: the tensile reset dmax(delta) amplifies the 2e-18 m
periodic-image round-off of delta by up to ~100 near delta = 0).
"""

import json

import numpy as np
import pytest

from mesocontact import cli, law
from mesocontact.scenes.crosschecks.crosscheck import BRANCH_NAMES, crosscheck, format_report


@pytest.fixture(scope="module")
def packing():
    # 80 grains, 150 steps: ~1 s (LAMMPS 0.1 s, synchronised 0.3 s, free 0.1 s)
    return crosscheck("packing", n=80, steps=150, seed=1)


def test_packing_forces_and_history_match_lammps_every_step(packing):
    """Mode (a): per-atom forces to 1e-10 of the largest pair force of each step
    (measured 4e-14), dmax to 1e-10 delta_p (measured 6e-14), the same pairs in
    range in both engines, and x_{n+1} = x_n + dt v_{n+1/2} reproduced to the
    periodic wrap's round-off (velocity Verlet, docs/model.md sec. 8)."""
    r = packing
    assert r.passed, r.failures
    assert r.max_rel_force <= 1e-10
    assert r.max_dmax_rel <= 1e-10
    assert r.max_k2_rel <= 1e-10
    assert r.pair_mismatch == 0
    box = 2e-3 * 5                     # lattice of 5^3 sites, spacing 2 mm
    assert r.max_reconstruction <= 4 * np.finfo(float).eps * box


def test_packing_visits_every_branch(packing):
    """Loading, k2 un/reloading, tensile (-kc delta), non-contact adhesion
    (docs/model.md secs. 4-5) and the kp limit branch beyond delta_p (eq. 11) are all
    visited in LAMMPS (pair/local) and in the synchronised reference, by many
    distinct pairs."""
    r = packing
    for name in BRANCH_NAMES.values():
        assert r.branch_lammps[name] > 0, name
        assert r.branch_reference[name] > 0, name
        assert r.branch_pairs[name] >= 10, name
    # steps that are not tensile get the same code from both engines; tensile steps
    # may be reported as k2 by single() (re-evaluated from the lowered history)
    assert set(r.branch_mismatch) <= {(3, 2)}
    assert r.branch_lammps["loading"] == r.branch_reference["loading"]
    assert r.branch_lammps["non-contact"] == r.branch_reference["non-contact"]


def test_packing_free_run_agrees_to_roundoff_growth(packing):
    """Mode (b): over the first 10 steps (w t ~ 1, no chaotic amplification yet) the
    trajectories agree within the bound implied by mode (a)'s tolerance (~1e-12 a;
    measured: bit-identical); later the difference grows but stays far below a
    (measured 2e-15 a after 150 steps)."""
    r = packing
    assert r.tol_free < 1e-11
    assert np.max(r.free_dx_rel[:10]) <= r.tol_free
    assert np.max(r.free_dx_rel) < 1e-10
    assert np.max(r.free_dv_rel) < 1e-10


@pytest.mark.parametrize("kw", [
    dict(),                                        # reversible adhesion, damping, unequal radii
    dict(adhesion="jumpin", unloading="sqrt"),     # touched flag propagated from LAMMPS overlaps
    dict(frozen=True, radius2=3e-3),               # frozen substrate partner (fix freeze)
], ids=["reversible", "jumpin-sqrt", "frozen"])
def test_impact_matches_lammps_through_every_branch(kw):
    """A head-on collision at chi = 2 with adhesion and damping: the synchronised
    forces agree to 1e-10 (measured <= 2e-14), and since two grains are not
    chaotic the free-running trajectories agree to round-off over the whole
    collision (measured |dx| <= 1e-16 a, |dv| <= 4e-16 v)."""
    r = crosscheck("impact", steps=300, require_branches=True, **kw)
    assert r.passed, r.failures
    assert r.max_rel_force <= 1e-10
    assert r.max_dmax_rel <= 1e-12
    assert np.max(r.free_dx_rel) <= 1e-12
    assert np.max(r.free_dv_rel) <= 1e-12
    assert r.branch_lammps["dmax>delta_p"] > 0 and r.branch_lammps["non-contact"] > 0


def test_crosscheck_detects_a_force_error(monkeypatch):
    """A relative force error of 1e-8 in the reference law must fail mode (a)."""
    real = law.contact_force

    def wrong(*args, **kwargs):
        res = real(*args, **kwargs)
        return res._replace(force=res.force * (1.0 + 1e-8))

    monkeypatch.setattr(law, "contact_force", wrong)
    r = crosscheck("impact", steps=120)
    assert not r.passed
    assert 1e-9 < r.max_rel_force < 1e-7
    assert any("force" in f for f in r.failures)


@pytest.fixture(scope="module")
def friction_packing():
    # 80 spinning grains with friction, 200 steps: ~2 s
    return crosscheck("packing", n=80, steps=200, seed=1, friction=True)


def test_packing_with_friction_matches_lammps_forces_and_torques(friction_packing):
    """With tangential friction (two species, mixed 1-2 pair, grains spinning):
    per-atom forces and torques agree every step to 1e-10 of the step's largest
    pair force (largest tangential force times the largest radius), measured
    6e-14 for both; the springs are carried by the reference itself (LAMMPS's
    pair/local reports them re-evaluated), so the torques also check that the
    two engines' springs stay together step after step.  Contacts both stick and
    slide, many times, so both sides of the Coulomb limit are compared; the
    free runs agree to round-off growth as without friction."""
    r = friction_packing
    assert r.passed, r.failures
    assert r.max_rel_force <= 1e-10
    assert r.max_rel_torque <= 1e-10
    assert r.max_dmax_rel <= 1e-10
    assert r.pair_mismatch == 0
    assert r.stick > 500 and r.slip > 500
    assert np.max(r.free_dx_rel[:10]) <= r.tol_free
    assert np.max(r.free_dx_rel) < 1e-10


def test_crosscheck_detects_a_tangential_force_error(monkeypatch):
    """A relative error of 1e-8 in the reference's tangential force must fail
    the torque comparison (the torque is the tangential force alone)."""
    real = law.tangential_force

    def wrong(*args, **kwargs):
        res = real(*args, **kwargs)
        return res._replace(force=res.force * (1.0 + 1e-8))

    monkeypatch.setattr(law, "tangential_force", wrong)
    r = crosscheck("packing", n=40, steps=60, seed=2, friction=True, require_branches=False)
    assert not r.passed
    assert 1e-9 < r.max_rel_torque < 1e-7
    assert any("torque" in f for f in r.failures)


def test_frictionless_report_has_no_torque_numbers(packing):
    assert packing.max_rel_torque is None and packing.stick == packing.slip == 0
    assert "friction:" not in format_report(packing)


def test_missing_branch_fails_loudly():
    """Without adhesion the non-contact branch is never visited: with branch
    checking on, that is a failure that names the branch."""
    r = crosscheck("impact", steps=200, adhesion="none", require_branches=True)
    assert r.max_rel_force <= 1e-10
    assert not r.passed
    assert any("non-contact" in f for f in r.failures)


def test_cli_prints_table_last_line_and_exit_code(capsys):
    """``mesocontact crosscheck``: table, then 'max relative force difference: X',
    or one JSON object last with --json; exit 1 when X exceeds --tol."""
    assert cli.main(["crosscheck", "--scene", "impact", "--steps", "150"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-1].startswith("max relative force difference: ")
    assert float(out[-1].split(":")[1]) <= 1e-10
    assert cli.main(["crosscheck", "--scene", "impact", "--steps", "150", "--json",
                     "--tol", "1e-30"]) == 1
    out = capsys.readouterr().out.strip().splitlines()
    d = json.loads(out[-1])
    assert d["passed"] is False and d["max_rel_force"] > 1e-30
    assert out[-2].startswith("max relative force difference: ")


def test_cli_friction_is_for_the_packing(capsys):
    """Friction with the head-on impact is a parameter error: exit 2 and one line
    from the CLI, ValueError from the API."""
    assert cli.main(["crosscheck", "--scene", "impact", "--friction"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "friction" in err[0] and "packing" in err[0]
    with pytest.raises(ValueError, match="packing"):
        crosscheck("impact", friction=True)


def test_format_report_mentions_both_modes(packing):
    text = format_report(packing)
    assert "(a) synchronised" in text and "(b) free-running" in text
    assert text.splitlines()[-1].startswith("max relative force difference:")


# ------------------------------------------------------------------ walls
@pytest.fixture(scope="module")
def box():
    # 120 spinning grains between 4 walls (one a descending, shearing lid), 200 steps: ~3 s
    return crosscheck("box", n=120, steps=200, seed=1)


def test_box_walls_match_fix_wall_gran_luding_every_step(box):
    """Plane walls (docs/model.md sec. 11) in both engines: per-atom forces and torques
    (pairs + walls + gravity) agree every step to 1e-10 of the step's largest normal
    (tangential) force (measured 3.7e-14 and 3.9e-14: the pairs' periodic-image
    round-off dominates); each wall fix's per-grain contacts array agrees to
    round-off (measured: fn 5.1e-16 of the largest normal force, dmax 2.5e-16
    delta_p, k2 4.4e-16 relative, delta bit-identical), as do its global vector
    (the force on each wall, 4.2e-16 of the sum of the forces on it) and its
    energy (6.5e-16); the same grains touch the same walls with the same counts,
    and every wall contact is on the same branch in both (the fix reports the
    branch of the step itself).  At 300 grains and 500 steps (the CLI default)
    the same numbers are 6.1e-14, 4.5e-14, 8.4e-16, 5.4e-16, 1.3e-15."""
    r = box
    assert r.passed, r.failures
    assert r.max_rel_force <= 1e-10 and r.max_rel_torque <= 1e-10
    w = r.walls
    assert w.nwalls == 4
    assert w.max_fn_rel <= 1e-10 and w.max_force_rel <= 1e-10 and w.max_energy_rel <= 1e-10
    assert w.max_dmax_rel <= 1e-10 and w.max_k2_rel <= 1e-10
    assert w.max_delta_diff <= 1e-12 * 1e-3          # 1e-12 of a grain radius
    assert w.contact_mismatch == 0 and w.ncontact_mismatch == 0 and w.branch_mismatch == {}
    assert np.max(r.free_dx_rel[:10]) <= r.tol_free


def test_box_wall_contacts_visit_every_branch_stick_and_slide(box):
    """Wall contacts load, unload on k2, go tensile, hold by adhesion beyond contact
    and pass the kp limit (docs/model.md secs. 4-5, 11), each in many distinct
    (wall, grain) contacts, in LAMMPS and in the reference alike; they both stick
    and slide (sec. 10)."""
    w = box.walls
    for code, name in BRANCH_NAMES.items():
        assert w.branch_lammps[code] == w.branch_reference[code] > 0, name
        assert w.branch_grains[code] >= 5, name
    assert w.stick > 500 and w.slip > 500
    text = format_report(box)
    assert "walls (4, fix wall/gran/luding)" in text and "wall branch visits" in text


def test_box_with_jumpin_walls_matches_lammps():
    """Jump-in adhesion at the walls: the reference carries each grain's touched flag
    from its own previous evaluation (LAMMPS does not output it) and still agrees
    with the fix every step (measured fn 5.3e-16, forces 4.4e-14), with the same
    branches."""
    r = crosscheck("box", n=60, steps=150, seed=2, adhesion="jumpin", require_branches=False)
    assert r.passed, r.failures
    assert r.walls.max_fn_rel <= 1e-10 and r.walls.branch_mismatch == {}
    assert r.walls.branch_lammps[4] > 0              # non-contact adhesion after touching


def test_crosscheck_detects_a_wall_coefficient_error(monkeypatch):
    """k1 of the moving lid perturbed by 1e-8 (relative) in the reference only must
    fail the wall comparison: the lid's first-loading force k1 delta is then off by
    1e-8 of itself (measured: fn 4.0e-9 of the largest normal force, the force on
    the lid 8.0e-9 of its sum; round-off is 1e-15)."""
    from mesocontact.engines import walls as walls_mod

    real_init = walls_mod.WallSet.__init__

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        lid = self._laws[3]
        self._laws[3] = lid._replace(coeffs=lid.coeffs._replace(k1=lid.coeffs.k1 * (1 + 1e-8)))

    monkeypatch.setattr(walls_mod.WallSet, "__init__", init)
    r = crosscheck("box", n=60, steps=80, seed=1, require_branches=False)
    assert not r.passed
    assert 1e-10 < r.walls.max_fn_rel < 1e-7
    assert any("walls: max relative normal force" in f for f in r.failures)


def test_cli_box_scene(capsys):
    assert cli.main(["crosscheck", "--scene", "box", "--n", "40", "--steps", "60"]) == 0
    out = capsys.readouterr().out
    assert "crosscheck box: 40 grains" in out and "walls (4" in out
    assert cli.main(["crosscheck", "--scene", "box", "--adhesion", "none"]) == 2
    assert "box" in capsys.readouterr().err
