"""Die compaction (mesocontact.scenes.packings.die): uniaxial confined compaction of sticky grains.

200 sticky grains (Bo = 5, beta = 1, mu = 0.5) poured into a die of radius 5 a0 make
a loose bed about 14 d high (solid fraction ~0.38); the piston comes down at
0.03 m/s to 5 kPa and goes back up. About 10 s per run; three runs (lubricated
die, die with wall friction, lubricated die to 10 kPa) and one small CLI run.
Measured (seed 1, lubricated): peak at strain 0.40, balance +0.25 % of the load,
KE/PE 1.4e-3, irreversible strain 0.318, 82 % of the contacts on the limit branch;
to 10 kPa: irreversible strain 0.340, 92 % on the limit branch; wall friction 0.5:
the side wall takes 77 % of the piston force.

Forces are the z components the grains exert on the walls, averaged over a window
of N steps (0.1 a0 of piston travel); momentum of the grains (gravity, the three
walls and the pair forces, which cancel) gives

    F_floor + F_piston + F_side + M g = -M (v_cm(end) - v_cm(start)) / T  (+ O(F/N)),

the O(F/N) being velocity Verlet's half-step ends, (F_net(start) - F_net(end))/(2N).
"""

import contextlib
import io
import json
import math
import os
import warnings

import numpy as np
import pytest

from mesocontact import cli
from mesocontact.engines.lammps import LammpsWarning
from mesocontact.scenes.packings.die import DieConfig, die

N = 200


def _run(**kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = die(n=N, **kw)
    return result, [w for w in caught if issubclass(w.category, LammpsWarning)]


@pytest.fixture(scope="module")
def lubricated():
    return _run()


@pytest.fixture(scope="module")
def rough_walls():
    return _run(wall_mu=0.5)


@pytest.fixture(scope="module")
def harder():
    return _run(target_stress=10000.0)


def _all(*runs):
    return [r for r, _ in runs]


# ------------------------------------------------------------- force balance
def test_momentum_closes_the_wall_force_balance_in_every_window(lubricated, rough_walls):
    """Floor + piston + side wall + weight = -M dv_cm/dt, window by window (Newton's
    second law for all grains; the walls' reported forces are the ones they apply).
    The half-step ends of velocity Verlet leave (F_net(start) - F_net(end))/(2N); by
    the triangle inequality |F_net| <= |F_floor| + |F_piston| + |F_side| + M g, so
    the residual is below that sum over N (measured: 1.9e-4 of F_piston + M g)."""
    for r in _all(lubricated, rough_walls):
        n = r.config.sample_steps
        scale = np.abs(r.floor_force) + np.abs(r.piston_force) + np.abs(r.side_force) + r.weight
        assert np.all(np.abs(r.balance + r.inertia) <= scale / n), \
            np.max(np.abs(r.balance + r.inertia) / scale) * n


def test_quasi_static_peak_balances_floor_piston_side_wall_and_weight(lubricated, rough_walls):
    """At the peak the grains barely accelerate (KE/PE < 1e-2): F_floor + F_piston +
    F_side + M g = 0 within 1 % of the load F_piston + M g (measured 0.25 % and
    0.37 %: the bed's small rearrangements). The weight is 4 % of the load here, so
    the balance fails if the weight or any wall's force were missing or mis-signed."""
    for r in _all(lubricated, rough_walls):
        k = r.peak
        load = r.piston_force[k] + r.weight
        assert r.reached_target
        assert r.ke_ratio[k] < 1e-2, r.ke_ratio[k]
        assert r.weight > 0.03 * load
        assert abs(r.balance[k]) < 1e-2 * load, (r.balance[k], load)


def test_lubricated_die_wall_carries_no_axial_force(lubricated):
    """Without friction a zcylinder contact pushes along the radius only (its normal
    has no z component), so f_side[3] vanishes and the floor takes the piston's
    force and the weight alone (docs/fix_wall_gran_luding.md)."""
    r, _ = lubricated
    assert np.max(np.abs(r.side_force)) <= 1e-12 * r.piston_force.max()
    k = r.peak
    assert -r.floor_force[k] == pytest.approx(r.piston_force[k] + r.weight, rel=1e-2)


def test_wall_friction_carries_part_of_the_load_down_the_die_wall(rough_walls):
    """Janssen: grains pushed down slide along the wall, whose friction (mu = 0.5)
    holds them up, so the wall is dragged down (F_side < 0 while loading) and the
    floor sees less than the piston force plus the weight (measured: 28 % of it
    at an aspect ratio H/D ~ 1.3; Janssen's exp(-4 mu K H/D) < 0.9 for any K > 0.05)."""
    r, _ = rough_walls
    loaded = r.loading & (r.stress > 0.1 * r.config.target_stress)
    assert np.all(r.side_force[loaded] < 0.0)
    k = r.peak
    assert -r.floor_force[k] < 0.9 * (r.piston_force[k] + r.weight)
    assert -r.side_force[k] > 0.1 * r.piston_force[k]


# -------------------------------------------------------------- plasticity
def test_unloading_runs_below_loading_and_leaves_an_irreversible_strain(lubricated):
    """Plastic contacts (k1 < kp) unload on the stiffer k2 > k1 from a larger
    overlap (eqs. 8-10): at every strain between release and peak the unloading
    stress lies below the loading one, the piston loses contact at a positive
    strain, and the bed left behind keeps that strain (its height agrees with the
    release point of the curve within 0.02; measured 0.318 and 0.322). The loop
    encloses the dissipated work: less work comes back than went in."""
    r, _ = lubricated
    load_s, load_p = r.strain[r.loading], r.stress[r.loading]
    un_s, un_p = r.strain[~r.loading], r.stress[~r.loading]
    inside = (un_s > r.release_strain) & (un_s < r.peak_strain - 0.005)
    assert inside.sum() >= 5
    assert np.all(un_p[inside] < np.interp(un_s[inside], load_s, load_p))
    assert r.irreversible_strain > 0.1
    assert r.irreversible_strain < r.peak_strain
    assert abs(r.irreversible_strain - r.release_strain) < 0.02
    assert r.work_unloading < 0.8 * r.work_loading


def test_a_higher_peak_stress_leaves_more_irreversible_strain(lubricated, harder):
    """The same poured bed (same seed) loaded on to 10 kPa: more contacts pass
    delta_p and end on the limit branch k2 = kp (eq. 11; measured 82 % -> 92 %),
    and more of the compaction stays (measured 0.318 -> 0.340)."""
    soft, _ = lubricated
    hard, _ = harder
    assert hard.height0 == soft.height0          # the same pour
    assert hard.peak_stress > 1.8 * soft.peak_stress
    assert hard.limit_fraction > soft.limit_fraction + 0.03
    assert hard.irreversible_strain > soft.irreversible_strain + 0.01


def test_no_lammps_warning_at_the_recommended_time_step(lubricated, rough_walls, harder):
    """dt comes from Params.recommended_dt for the lightest grain pair and, with
    mr = m, for a grain on the wall; LAMMPS checks both (the pair style and each
    wall fix warn above t_c/20), and the scene forwards whatever LAMMPS warns."""
    for r, caught in (lubricated, rough_walls, harder):
        assert not caught, [str(w.message) for w in caught]
        assert r.config.dt <= r.config.wall.recommended_dt(r.config.lightest_mass)


# ------------------------------------------------------------------ interface
def test_die_cli_json_plot_and_the_quasi_static_warning(tmp_path):
    """A small run through the command line with a piston too fast to be quasi-static
    (0.2 m/s: KE/PE at the peak ~0.4, measured 0.023 at 0.05 m/s, and the ratio grows
    as the speed squared): the user is warned, and gets the report, the JSON line and
    the PNG."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.warns(RuntimeWarning, match="quasi-static"):
        code = cli.main(["die", "--n", "120", "--target", "1500", "--speed", "0.2",
                         "--json", "--quiet", "--plot", "--outdir", str(tmp_path)])
    text = out.getvalue()
    assert code == 0, text
    data = json.loads(text.strip().splitlines()[-1])
    for key in ("peak_stress", "irreversible_strain", "limit_fraction", "peak_forces",
                "loading", "unloading", "wall_coeff"):
        assert key in data, key
    assert data["peak_stress"] >= 1500.0 and data["reached_target"]
    assert data["wall_coeff"] == "100.0 500.0 0.0 0.05 damping 0.01"
    assert "irreversible strain" in text and "force balance" in text
    assert os.path.getsize(data["figure"]) > 10_000


@pytest.mark.parametrize("kw, word", [
    (dict(wall_mu=-0.1), "wall_mu"), (dict(target_stress=0.0), "target_stress"),
    (dict(die_radius=2.0), "die_radius"), (dict(max_strain=1.0), "max_strain"),
    (dict(piston_speed=math.inf), "piston_speed")])
def test_bad_die_parameters_are_refused_by_name(kw, word):
    with pytest.raises(ValueError, match=word):
        DieConfig(**kw)
