"""Time-step convergence of e against the exact solver (mesocontact.scenes.crosschecks.convergence).

Velocity Verlet (docs/model.md sec. 8) is second order for smooth forces. The law
has kinks (contact on/off, k1 -> kp, k2 -> -kc: force continuous, slope
jumps), each costing one step an O(dt^2) error whose constant depends on
where in the step it falls, so the error of e is bounded by C dt^2 but
scatters under that bound (benchmarks/convergence.md). Jumps of the force
(viscous damping switching on at delta = 0 and evaluated at the half-step
velocity, jump-in adhesion) make it first order.

The bounds below come from the measured sweeps (dt = t_c(kp)/N):
default |e - e_exact| N^2 <= 0.6, damped |e - e_exact| N <= 0.06 (N >= 30);
the tests allow a factor ~1.7 above the largest value seen.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import mesocontact
from mesocontact.engines.lammps import LammpsWarning
from mesocontact.timestep import TimestepWarning
from mesocontact.scenes.crosschecks import convergence as cv

N_FINEST = 1e4


def coarse_sweep(case, ns, **kwargs):
    """A LAMMPS sweep that goes above the advised time step (t_c/20) on purpose
    (its warm-up impact is at t_c/10): the time-step warning must reach Python,
    once for each such step (Python's guard, docs/model.md sec. 14.4; LAMMPS's
    own is not repeated)."""
    with pytest.warns(TimestepWarning, match="exceeds 1/20 of the shortest contact time") as rec:
        res = cv.run_case(case, ns, **kwargs)
    assert not [w for w in rec if issubclass(w.category, LammpsWarning)
                and "timestep" in str(w.message)]
    above = {round(float(n), 9) for n in list(ns) + [10.0] if n < 20.0}   # kp is the stiffest
    warned = [w for w in rec if issubclass(w.category, TimestepWarning)]
    assert len(warned) == len(above), [str(w.message) for w in warned]
    return res


@pytest.fixture(scope="module")
def default_sweep():
    # LAMMPS densely (4 per decade), the slower reference engine on every other
    # decade-half (a subset of the same N), both down to dt = t_c(kp)/10^4
    lmp = coarse_sweep("default", cv.sweep_ns(10, N_FINEST, 4), engines=("lammps",))
    ref = coarse_sweep("default", cv.sweep_ns(10, N_FINEST, 2), engines=("reference",))
    return lmp, ref


def rows_by_n(result):
    return {round(r["n"], 6): r for r in result["rows"]}


def test_finest_step_error_is_below_1e_4_for_both_engines(default_sweep):
    for res in default_sweep:
        finest = max(res["rows"], key=lambda r: r["n"])
        assert finest["n"] == pytest.approx(N_FINEST)
        assert finest["error"] <= 1e-4, finest
        assert finest["error"] <= 1e-8, finest    # measured 4.3e-10 (the dt^2 bound gives 6e-9)


def test_default_case_error_is_bounded_by_dt_squared(default_sweep):
    # order 2 as a bound: |e - e_exact| <= C (dt/t_c)^2 over the asymptotic range
    for res in default_sweep:
        for r in res["rows"]:
            if r["n"] >= cv.FIT_MIN_N:
                assert r["error"] * r["n"] ** 2 <= 1.0, r


def test_default_case_fitted_order_is_two(default_sweep):
    # raw least squares through every point: scatter from the kink phases
    # (stderr ~0.2 with 11 points); the envelope of the half-decade maxima is
    # the order of the bound and much steadier (2.01-2.11 in the 8/decade sweep)
    lmp, ref = default_sweep
    f = lmp["order"]["lammps"]
    assert f["npoints"] >= 9
    assert 1.5 <= f["p"] <= 2.5, f
    assert 1.7 <= f["p_bound"] <= 2.3, f
    g = ref["order"]["reference"]
    assert 1.5 <= g["p"] <= 2.5, g


def test_reference_engine_has_the_same_errors_as_lammps(default_sweep):
    # the reference replicates LAMMPS step by step: same e to round-off at every
    # dt, hence the same convergence (its fitted order is LAMMPS's)
    lmp, ref = (rows_by_n(r) for r in default_sweep)
    shared = sorted(set(lmp) & set(ref))
    assert len(shared) == len(ref) >= 7
    for n in shared:
        assert abs(lmp[n]["e"] - ref[n]["e"]) <= 1e-12, n


def test_damping_makes_the_convergence_first_order():
    res = coarse_sweep("damped", cv.sweep_ns(30, 10**3.5, 4), engines=("lammps",))
    for r in res["rows"]:
        assert r["error"] * r["n"] <= 0.1, r           # measured <= 0.055
    assert 0.6 <= res["order"]["lammps"]["p"] <= 1.4, res["order"]
    # and clearly not second order: the error times N^2 grows with N
    big = [r["error"] * r["n"] ** 2 for r in res["rows"] if r["n"] >= 1000]
    assert max(big) > 10.0


def test_jumpin_adhesion_makes_the_convergence_first_order():
    res = coarse_sweep("jumpin", cv.sweep_ns(100, 10**3.5, 4), engines=("lammps",))
    for r in res["rows"]:
        assert r["error"] * r["n"] <= 0.03, r          # measured <= 0.017
    big = [r["error"] * r["n"] ** 2 for r in res["rows"] if r["n"] >= 1000]
    assert max(big) > 5.0                              # second order would keep it < 1


def test_cli_prints_table_and_json_last(tmp_path):
    # run from tmp_path (the plot lands there) with this checkout's package first
    pkg_root = os.path.dirname(os.path.dirname(os.path.abspath(mesocontact.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [pkg_root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    out = subprocess.run(
        [sys.executable, "-m", "mesocontact", "convergence", "--quick", "--max-n", "100",
         "--engines", "lammps", "--json", "--plot", "--no-progress"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "fitted order" in out.stdout
    data = json.loads(out.stdout.strip().splitlines()[-1])
    assert {"rows", "order"} <= set(data)
    assert set(data["rows"][0]) >= {"engine", "case", "dt_over_tc", "error", "wall_s"}
    assert len(data["rows"]) >= 5 and np.isfinite(data["order"]["lammps"])
    assert (tmp_path / "convergence.png").stat().st_size > 10_000
