"""Many-grain scenes (mesocontact.scenes.packing, .compaction): a bed poured under gravity
and a compaction.

Small beds keep the file under a minute: 200 grains on a 5 x 5 rough floor make a
bed about 7 d high, so the bulk slab (2 d above the floor, 2 d below the free
surface) is about 3 d thick and holds ~60 grains. Measured on this scene
(seeds 1-4): dry phi = 0.576-0.593 (seed-to-seed standard deviation ~0.007),
Z = 5.0-5.3; Bo = 10: phi = 0.466-0.492 (seeds 1-3), Z ~ 4.9-5.0 (seeds 1-8:
0.446-0.493, standard deviation 0.0155); Bo = 10 with rolling resistance mu_r =
0.3: phi = 0.387-0.407 (seeds 1-3; seeds 1-8: 0.366-0.407), Z = 3.5-3.8. About 3-4 s
per pour, twice that with rolling resistance (its damping halves the time step).
"""

import contextlib
import io
import json
import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

from conftest import last_crossing
from mesocontact import cli
from mesocontact.scenes import packing
from mesocontact.scenes.compaction import compact

SMALL = dict(n=200, floor_cells=5)
DRY_SEEDS = (1, 2, 3)
STICKY_SEEDS = (1, 2, 3)      # three: the rolling test measures their scatter
BOND = 10.0
ROLLING = 0.3


def _cli_json(argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli.main(argv)
    assert code == 0, out.getvalue()
    return out.getvalue(), json.loads(out.getvalue().strip().splitlines()[-1])


@pytest.fixture(scope="module")
def dry_cli():
    """`mesocontact pack --n 200 --floor 5 --seed 1 --json`: the dry bed of seed 1."""
    return _cli_json(["pack", "--n", str(SMALL["n"]), "--floor", str(SMALL["floor_cells"]),
                      "--seed", str(DRY_SEEDS[0]), "--json", "--quiet"])


@pytest.fixture(scope="module")
def dry(dry_cli):
    """Packing fractions of dry frictional beds, seeds 1-3 (seed 1 from the CLI), and
    the full results of seeds 2 and 3."""
    results = [packing.pack(seed=s, **SMALL) for s in DRY_SEEDS[1:]]
    phis = [dry_cli[1]["packing_fraction"]] + [r.packing_fraction for r in results]
    return np.array(phis), results


@pytest.fixture(scope="module")
def sticky():
    return [packing.pack(seed=s, bond=BOND, **SMALL) for s in STICKY_SEEDS]


@pytest.fixture(scope="module")
def sticky_rolling():
    """The sticky beds of ``sticky`` (same seeds, Bo), with rolling resistance mu_r = 0.3."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        beds = [packing.pack(seed=s, bond=BOND, rolling=ROLLING, **SMALL) for s in STICKY_SEEDS]
    return beds, caught


@pytest.fixture(scope="module")
def compaction():
    return compact(n=150, dphi=0.03)


# ------------------------------------------------------------ geometry helpers
def test_slab_volume_fraction_is_exact_for_cut_spheres():
    """A sphere inside the slab counts fully, one centred on a plane by half
    (the segment volume pi [r^2 h - ((z2-z)^3 - (z1-z)^3)/3])."""
    r = np.array([1.0, 1.0, 1.0])
    z = np.array([5.0, 2.0, 20.0])          # inside, centred on zlo, outside
    phi = packing.slab_volume_fraction(z, r, 2.0, 8.0, area=10.0)
    assert phi == pytest.approx((4 / 3 * math.pi * 1.5) / 60.0, rel=1e-12)


def test_coordination_culls_rattlers_iteratively():
    """A chain end with one contact is a rattler; removing it leaves its partner
    with one live contact, which is then culled too. Floor contacts count."""
    grains = [1, 2, 3, 4, 5]
    floor = [100]
    pairs = [(1, 2), (2, 3), (3, 1), (1, 100), (3, 4), (4, 5)]
    contacts, rattler, backbone = packing.coordination(pairs, grains, floor)
    assert contacts.tolist() == [3, 2, 3, 2, 1]
    assert rattler.tolist() == [False, False, False, True, True]
    assert backbone.tolist() == [3, 2, 2, 0, 0]


# ------------------------------------------------------------------- pouring
def test_pack_cli_json_reports_packing_fraction_and_coordination(dry_cli):
    text, data = dry_cli
    for key in ("packing_fraction", "coordination", "n", "bond", "wall_time"):
        assert key in data, key
    assert data["n"] == SMALL["n"] and data["bond"] == 0.0
    assert data["settled"]
    assert "packing fraction" in text and "coordination" in text


def test_dry_frictional_bed_is_a_random_packing(dry):
    """Dry grains with mu = 0.5 deposited gently (drag-limited at 0.1 m/s) pack
    between random loose packing (~0.55 for frictional spheres sedimented slowly,
    Onoda & Liniger 1990, Jerkins et al. 2008; about 0.58 for mu = 0.5 in
    simulations, Silbert 2010) and random close packing (~0.64, reached by
    frictionless or vigorously tapped grains; this scene with mu = 0 gives 0.638). Radii uniform in a(1 +- 0.1) shift both limits by
    less than 0.005, so [0.55, 0.64] holds for every seed."""
    phis, _ = dry
    assert np.all((phis > 0.55) & (phis < 0.64)), phis


def test_adhesion_loosens_the_bed_beyond_seed_scatter(dry, sticky):
    """Bo = fa/(m0 g) = 10 with friction: grains stick where they first touch
    (capture below v_f^a = fa/sqrt(m kca) ~ 0.07 m/s, eq. 20, reached after the
    first inelastic bounce at 0.1 m/s) instead of rolling into pockets.
    Measured: phi drops by ~0.11 while the dry seed-to-seed scatter is ~0.007;
    required: every sticky bed looser than every dry one, and the mean drop more
    than three (pooled) standard deviations."""
    phis, _ = dry
    sphis = np.array([r.packing_fraction for r in sticky])
    assert all(r.settled for r in sticky)
    assert sphis.max() < phis.min(), (phis, sphis)
    scatter = max(np.std(phis, ddof=1), np.std(sphis, ddof=1))
    assert phis.mean() - sphis.mean() > 3 * scatter, (phis, sphis, scatter)


def test_floor_grains_never_move(dry, sticky):
    """fix freeze and no integration for the floor: positions are bit-identical."""
    _, results = dry
    for r in results + sticky:
        assert r.floor_displacement == 0.0


def test_settled_dry_bed_exceeds_frictional_isostatic_coordination(dry):
    """A rigid packing of frictional spheres needs as many constraints as degrees of
    freedom: 3 per contact (normal and two tangential), 6 per grain, so
    3 N Z / 2 >= 6 N, Z >= d + 1 = 4 (rattlers excluded). Under gravity contacts
    are slightly compressed, so a settled bed lies above the bound (measured
    5.0-5.3) and, for mu = 0.5, below the frictionless isostatic value 6 plus a
    margin for the compression."""
    _, results = dry
    for r in results:
        assert r.settled
        assert 4.0 < r.coordination < 6.5, r.coordination


# ------------------------------------------------------- rolling resistance
def test_rolling_springs_are_kt_and_the_critical_damping_of_two_mean_grains():
    """pair_coeff ... rolling kr mu_r gamma_r (docs/model.md sec. 12) with kr = kt and
    gamma_r = 2 sqrt(kr m_rot): two equal grains turning against each other
    (w_j = -w_i: no slip at the contact point) feel a'^2 (kr theta + gamma_r theta')
    each, so I theta''/2 = -a'^2 (...), a spring-dashpot of mass I / (2 a'^2) with
    I = 2/5 m0 a0^2, a' = a0/2: 0.8 m0. Twisting the same with ko = kt. The floor and
    the side walls of the box (with friction) get the same springs; frictionless side
    walls none (they need tangential); without rolling the law is today's."""
    cfg = packing.PackConfig(bond=BOND, rolling=ROLLING, twisting=0.1, box=True, side_mu=0.2)
    kt = 2.0 / 7.0 * cfg.k1
    m0 = 4.0 / 3.0 * math.pi * cfg.radius ** 3 * cfg.density
    m_rot = (0.4 * m0 * cfg.radius ** 2) / (2.0 * (cfg.radius / 2.0) ** 2)
    gamma = 2.0 * math.sqrt(kt * m_rot)
    for p in (cfg.params, cfg.floor_params, cfg.side_params):
        assert p.rolling == pytest.approx((kt, ROLLING, gamma), rel=1e-14)
        assert p.twisting == pytest.approx((kt, 0.1, gamma), rel=1e-14)
        assert p.tangential[0] == pytest.approx(kt, rel=1e-15)
    frictionless = replace(cfg, side_mu=0.0)
    assert frictionless.side_params.rolling is None and frictionless.side_params.kt is None
    plain = packing.PackConfig(bond=BOND)
    assert plain.params.rolling is None and plain.params.twisting is None
    assert "rolling" not in packing.pour_input(plain)
    line = next(t for t in packing.pour_input(replace(plain, rolling=ROLLING)).splitlines()
                if t.startswith("pair_coeff * * "))
    words = line.split()
    r = words.index("rolling")
    assert [float(w) for w in words[r + 1:]] == pytest.approx([kt, ROLLING, gamma], rel=1e-14)


@pytest.mark.parametrize("kw, fragment", [
    (dict(rolling=0.1, mu=0.0), "rolling (0.1) resistance acts at contacts held by the "
                                "tangential spring: it needs mu > 0"),
    (dict(twisting=0.1, mu=0.0), "twisting (0.1) resistance"),
    (dict(rolling=-0.1), "rolling (-0.1) must be a finite number >= 0"),
    (dict(twisting=math.inf), "twisting (inf) must be a finite number >= 0"),
])
def test_bad_rolling_or_twisting_is_an_error_naming_it(kw, fragment):
    with pytest.raises(ValueError) as err:
        packing.PackConfig(**kw)
    assert fragment in str(err.value)


def test_time_step_resolves_the_rolling_damping_as_lammps_asks():
    """LAMMPS's check (docs/model.md sec. 14.1) also takes pi sqrt(m / kr) and
    pi m / gamma_r with m = 0.4 mr of the lightest pair; with the critical gamma_r the
    damping time (1.6e-4 s) is shorter than t_c(kp) = 2.8e-4 s. At 21 steps per t_c
    the scene's dt is below LAMMPS's limit t/20 (no warning), while the dt of the same
    bed without rolling is above it (LAMMPS warns): the scene's dt is the one that
    counts the rolling spring."""
    from mesocontact.engines.lammps import lammps_session

    cfg = packing.PackConfig(bond=BOND, rolling=ROLLING, steps_per_tc=21.0, **SMALL)
    naive = replace(cfg, rolling=0.0).dt
    assert cfg.dt < naive
    for dt, warns in ((cfg.dt, False), (naive, True)):
        text = packing.pour_input(cfg).replace(f"timestep {cfg.dt!r}", f"timestep {dt!r}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with lammps_session() as lmp:
                lmp.commands_string(text + "run 0 post no\n")
        found = [str(w.message) for w in caught if "exceeds 1/20" in str(w.message)]
        assert bool(found) == warns, (dt, found)


def test_rolling_resistance_loosens_the_sticky_bed_beyond_seed_scatter(sticky, sticky_rolling):
    """With rolling resistance a sticky grain that lands on the bed cannot roll into a
    pocket either: it stays where it first touched, held by the sliding and the
    rolling limits (both shifted by the adhesion), and the beds are looser still.
    The seed-to-seed scatter is measured here, from the three independent seeds
    of each kind (sample standard deviations; measured: 0.013 without, 0.011 with
    mu_r = 0.3, phi = 0.466-0.492 and 0.387-0.407; seeds 1-8 gave 0.0155 and
    0.015).  Required: with the same seed the rolling bed looser by more than
    twice the larger of the two (measured drops 0.064, 0.064, 0.104: 4.8-7.8
    of them), the mean drop by more than three, and every rolling bed looser
    than every bed without.  The pours run without LAMMPS warnings."""
    beds, caught = sticky_rolling
    assert not caught, [str(w.message) for w in caught]
    plain_phi = np.array([r.packing_fraction for r in sticky])
    rolled_phi = np.array([r.packing_fraction for r in beds])
    assert len(plain_phi) >= 3
    sigma = max(np.std(plain_phi, ddof=1), np.std(rolled_phi, ddof=1))
    for plain, rolled in zip(sticky, beds):
        assert rolled.settled and rolled.config.seed == plain.config.seed
        assert rolled.packing_fraction < plain.packing_fraction - 2 * sigma, \
            (plain.packing_fraction, rolled.packing_fraction, sigma)
    assert plain_phi.mean() - rolled_phi.mean() > 3 * sigma, (plain_phi, rolled_phi, sigma)
    assert rolled_phi.max() < plain_phi.min()


def test_rolling_torques_carry_the_bed_below_the_frictional_isostatic_coordination(
        sticky, sticky_rolling):
    """Counting (rattlers excluded): force and torque balance are 6 equations per grain;
    a frictional contact carries 3 force components, so a rigid bed needs Z >= 4
    without rolling resistance; rolling torques add 2 unknowns per contact, so
    Z >= 12/5 = 2.4 with them. Measured (Bo = 10, seeds 1-8): Z = 4.8-5.2 without,
    3.5-3.8 with mu_r = 0.3 (standard deviations 0.12, 0.11): below 4 only because the
    rolling torques carry load. Required: Z > 4 without and 2.4 < Z < 4 with, seed by
    seed."""
    beds, _ = sticky_rolling
    for plain, rolled in zip(sticky, beds):
        assert plain.coordination > 4.0, plain.coordination
        assert 2.4 < rolled.coordination < 4.0, rolled.coordination


# ---------------------------------------------------------------- compaction
def test_compaction_is_irreversible(compaction):
    """Plastic contacts (k1 < kp) keep their deformation: the unloaded packing stops
    carrying load (pressure through 1 % of the peak) at a higher density than where
    the loading pressure rose through the same level, and between the two the
    unloading pressure lies below the loading one (measured: onset ~0.64,
    residual ~0.685)."""
    r = compaction
    assert r.phi_residual > r.phi_onset + 0.01, (r.phi_onset, r.phi_residual)
    load = dict(zip(np.round(r.phi[r.loading], 6), r.pressure[r.loading]))
    for f, p in zip(np.round(r.phi[~r.loading], 6), r.pressure[~r.loading]):
        if r.phi_onset < f < r.config.phi_max:
            assert p < load[f], (f, p, load[f])


def test_limit_branch_fraction_rises_with_density(compaction):
    """Contacts reach the limit branch when dmax >= delta_p = kp/(kp-k1) phi_f a12
    (eq. 11); the share grows with compression from ~0 at phi_start to most contacts
    at phi_max (measured 0 -> 0.94)."""
    r = compaction
    lim = r.limit_fraction[r.loading]
    assert lim[0] < 0.05
    assert lim[-1] > 0.8
    assert np.all(np.diff(lim) > -0.03), lim


# ----------------------------------------------------------------- the box
BOX = dict(n=300, floor_cells=6)


@pytest.fixture(scope="module")
def box_dry_cli():
    """`mesocontact pack --box --n 300 --floor 6 --json`: a dry bed in a box, seed 1."""
    return _cli_json(["pack", "--box", "--n", str(BOX["n"]), "--floor", str(BOX["floor_cells"]),
                      "--json", "--quiet"])


@pytest.fixture(scope="module")
def box_sticky():
    return packing.pack(box=True, bond=BOND, **BOX)


def test_window_volume_fraction_is_exact_for_spheres_cut_by_the_box():
    """A sphere inside the box counts fully, one centred on an edge of the box by a
    quarter, one centred on a corner by an eighth; a sphere cut by one face only
    agrees with the segment formula of slab_volume_fraction."""
    r = np.ones(3)
    x = np.array([[5.0, 5.0, 5.0], [0.0, 0.0, 5.0], [10.0, 10.0, 10.0]])
    phi = packing.window_volume_fraction(x, r, (0, 0, 0), (10, 10, 10))
    assert phi * 1000 == pytest.approx(4 / 3 * math.pi * (1 + 0.25 + 0.125), rel=1e-12)
    z = np.array([[5.0, 5.0, 2.3]])
    assert packing.window_volume_fraction(z, [1.0], (0, 0, 2), (10, 10, 8)) == pytest.approx(
        packing.slab_volume_fraction([2.3], [1.0], 2, 8, 100.0), rel=1e-12)


def test_window_volume_fraction_agrees_with_a_fine_grid():
    """A sphere cut by five faces at once: the exact integral against a 300^3 midpoint
    grid of the box (grid error ~1e-5)."""
    lo, hi = np.array([-0.7, -0.2, -1.2]), np.array([0.4, 1.3, 0.6])
    axes = [lo[k] + (np.arange(300) + 0.5) * (hi[k] - lo[k]) / 300 for k in range(3)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    grid = float(np.mean(X ** 2 + Y ** 2 + Z ** 2 < 1.0))
    exact = packing.window_volume_fraction(np.zeros((1, 3)), [1.0], lo, hi)
    assert exact == pytest.approx(grid, abs=5e-5)


def test_box_floor_carries_the_weight_at_rest(box_dry_cli, box_sticky):
    """Frictionless side walls push horizontally only, so at rest the floor carries the
    whole weight M g. Averaged over the window T after settling, momentum leaves
    F_floor + M g = -M (v_cm(end) - v_cm(start))/T, and |v_cm| <= sqrt(2 KE/M)
    (Cauchy-Schwarz) with the translational KE measured at both ends; so
    |F_floor/(M g) - 1| <= (sqrt(2 KE_start/M) + sqrt(2 KE_end/M))/(g T) (+ 1/N for
    the Verlet half-steps). That bound is below 2 % here (measured deviations
    < 1e-3): a floor that missed grains or the weight would fail."""
    _, data = box_dry_cli
    walls = [data["walls"], box_sticky.walls.summary()]
    for w in walls:
        c = box_sticky.config
        mass = w["weight"] / packing.GRAVITY
        ke = lambda per: per * c.n * c.weight_energy   # noqa: E731
        bound = (math.sqrt(2 * ke(w["ke_start"]) / mass) + math.sqrt(2 * ke(w["ke_end"]) / mass)) \
            / (packing.GRAVITY * w["window"]) + 1.0 / c.measure_steps
        assert bound < 0.02, bound
        assert abs(w["floor_ratio"] - 1.0) <= bound, (w["floor_ratio"], bound)
        assert w["side_z"] == 0.0


def test_adhesion_loosens_the_box_bed_as_in_the_periodic_cell(box_dry_cli, box_sticky):
    """Bo = 10 captures grains where they first touch (see the periodic scene), in the
    box too. The 2 d x 2 d measurement window scatters between seeds (measured, dry:
    0.566, 0.589, 0.617 for seeds 1-3; Bo = 10: 0.422, 0.499); required: the sticky
    bed looser by more than twice that scatter (0.05), measured 0.14."""
    _, data = box_dry_cli
    assert data["settled"] and box_sticky.settled
    assert data["box"] and data["window_d"] == pytest.approx([2.0, 4.0])
    assert box_sticky.packing_fraction < data["packing_fraction"] - 0.05, \
        (data["packing_fraction"], box_sticky.packing_fraction)
    assert 0.5 < data["packing_fraction"] < 0.66


def test_compact_subcommand_prints_an_irreversible_cycle_of_its_own_parameters(tmp_path):
    """``mesocontact compact`` (100 grains, dphi = 0.05, --plot): the contact it
    states is the reference set with kc = beta k1 and reversible adhesion
    fa = Bo m0 g, kca = fa / (0.05 a) (m0 = 4/3 pi a^3 rho, a = 1.1 mm, rho =
    2000 kg/m^3, g = 9.81), dt = t_c(kp)/50 of the lightest pair (radius
    0.9 a), all to 1e-12; phi follows the schedule 0.5 + k dphi up and down;
    the table it prints is its JSON to the printed digits; the cycle is
    irreversible: the pressure crossings of 1 % of the peak, recomputed here
    from the JSON arrays, have the unloading one at a higher phi (by > 0.01)
    and equal the reported phi_onset, phi_residual; the unloading pressure
    lies below the loading one in between; the limit-branch fraction rises
    from < 0.05 to > 0.9; the figure is written."""
    text, s = _cli_json(["compact", "--n", "100", "--dphi", "0.05", "--json", "--quiet",
                         "--plot", "--outdir", str(tmp_path)])
    lines = text.splitlines()
    a, rho, g = 1.1e-3, 2000.0, 9.81
    fa = 10.0 * 4.0 / 3.0 * math.pi * a**3 * rho * g
    mr = 0.5 * 4.0 / 3.0 * math.pi * (0.9 * a) ** 3 * rho
    words = s["pair_coeff"].split()
    assert [float(w) for w in words[:4]] == [100.0, 500.0, 100.0, 0.05]
    assert words[4:7] == ["damping", "0.01", "adhesion"] and words[7] == "reversible"
    assert float(words[8]) == pytest.approx(fa, rel=1e-12) == s["fa"]
    assert float(words[9]) == pytest.approx(fa / (0.05 * a), rel=1e-12)
    assert s["dt"] == pytest.approx(math.pi * math.sqrt(mr / 500.0) / 50.0, rel=1e-12)
    load, unload = s["loading"], s["unloading"]
    assert np.allclose(load["phi"], 0.5 + 0.05 * np.arange(7), rtol=0, atol=1e-12)
    assert np.allclose(unload["phi"], 0.75 - 0.05 * np.arange(6), rtol=0, atol=1e-12)
    table = [line.split() for line in lines
             if line.split()[:1] in (["loading"], ["unloading"]) and line.split()[1][0].isdigit()]
    assert len(table) == 13
    for row, (branch, k) in zip(table, [("loading", k) for k in range(7)]
                                + [("unloading", k) for k in range(6)]):
        src = load if branch == "loading" else unload
        assert row[0] == branch
        assert float(row[1]) == pytest.approx(src["phi"][k], abs=6e-5)
        assert float(row[2]) == pytest.approx(src["pressure"][k], abs=6e-3)
        assert float(row[3]) == pytest.approx(src["coordination"][k], abs=6e-3)
        assert float(row[4]) == pytest.approx(src["limit_fraction"][k], abs=6e-4)
    level = 0.01 * max(load["pressure"])
    onset = last_crossing(load["phi"], load["pressure"], level)
    residual = last_crossing(unload["phi"][::-1], unload["pressure"][::-1], level)
    print(f"\n1 % of the peak: loading crosses at phi {onset:.4f}, unloading at {residual:.4f}; "
          f"limit fraction {load['limit_fraction'][0]:.3f} -> {load['limit_fraction'][-1]:.3f}")
    assert s["p_tol"] == pytest.approx(level, rel=1e-12)
    assert s["phi_onset"] == pytest.approx(onset, rel=1e-9)
    assert s["phi_residual"] == pytest.approx(residual, rel=1e-9)
    assert residual > onset + 0.01
    p_load = dict(zip(np.round(load["phi"], 6), load["pressure"]))
    for f, p in zip(np.round(unload["phi"], 6), unload["pressure"]):
        if onset < f < 0.8:
            assert p < p_load[f], (f, p, p_load[f])
    assert load["limit_fraction"][0] < 0.05 and load["limit_fraction"][-1] > 0.9
    assert (tmp_path / "compaction.png").stat().st_size > 10_000
