"""pair gran/luding's history layout (docs/model.md sec. 3.1): which slots each contact
stores (dmax; touched with jump-in adhesion; the spring xi with friction), how
the layout grows when ``pair_coeff`` switches jump-in or friction on between
runs, and how a restart file's layout is honoured.

A layout that grows cannot carry the old history over (the new slots would be
garbage), so every contact starts afresh, with a warning: the continued run
must then be exactly a fresh run from the same positions and velocities
(``write_data`` at the switch, read by a new LAMMPS with the new coefficients),
and differ from one that kept the old dmax.  Scene: two reference grains stuck
together (chi = 0.8, inside the sticking window of eqs. 31, 35), switched at
step 330 on their k2 branch (dmax > delta), so the history matters.

The comparison was checked once by replacing the pair style instead
(``pair_style none`` then ``gran/luding``: a fresh history fix), which gives the
fresh run bitwise and differs from the kept one.
"""

import numpy as np
import pytest

from lammps_helpers import (
    A_REF, LOCAL_DUMP, MR_REF, REFERENCE, lammps_error, local_dump, read_state, run_lammps,
    two_grain_input)

SWITCH_WARNING = ("pair gran/luding: jump-in adhesion, friction, rolling or twisting "
                  "resistance was switched on between runs; contact history was reset")
SWITCHED_ON = {"friction": "tangential 40 0.5 0", "jump-in": "adhesion jumpin 1e-6 100"}
STATE = ("write_dump all custom {} id x y z vx vy vz omegax omegay omegaz "
         "modify format float %.17g sort id")


def stuck_pair():
    """Two reference grains that stick (chi = 0.8), dt = t_c(kp)/200: (input, dt)."""
    p = REFERENCE
    dt = p.contact_time(MR_REF, "kp") / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    return two_grain_input(p, v, dt, 0.37 * v * dt), dt


def fresh_input(data, coeff, dt):
    """A new LAMMPS reading ``data`` (no history) with ``pair_coeff * * coeff``."""
    return "\n".join([
        "units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
        "comm_modify vel yes", "pair_style gran/luding", f"read_data {data}",
        f"pair_coeff * * {coeff}", "neighbor 1e-4 bin", "fix 1 all nve/sphere",
        f"timestep {dt!r}", "compute pl all pair/local p1 p2 p3 p4",
        "compute pid all property/local patom1 patom2", "run 0",
        LOCAL_DUMP.format("after.fresh"), "run 300", STATE.format("final.fresh"), ""])


def check_reset(tmp_path, out_switch, coeff, dt, kept_final):
    """The switched run against a fresh run from switch.data: warning, history, trajectory."""
    (tmp_path / "in.fresh").write_text(fresh_input("switch.data", coeff, dt))
    out_fresh = run_lammps(["-in", "in.fresh"], tmp_path)
    before = local_dump(tmp_path / "before.dump")[(1, 2)]
    after, fresh = (local_dump(tmp_path / f"after.{t}")[(1, 2)] for t in ("switch", "fresh"))
    switched, started = (read_state(tmp_path / f"final.{t}") for t in ("switch", "fresh"))
    kept = read_state(tmp_path / kept_final)
    print(f"\nbefore the switch delta dmax k2 branch = {before}; after: {after}; fresh: {fresh};"
          f" switched vs fresh run {np.abs(switched - started).max():.3g}, vs history kept "
          f"{np.abs(switched - kept).max():.3g}")
    assert before[3] == 2 and before[1] > 1.05 * before[0]      # unloading: dmax > delta
    assert out_switch.count(SWITCH_WARNING) == 1 and SWITCH_WARNING not in out_fresh
    assert after[1] == after[0] and after[3] == 1               # reset: loading again
    assert np.array_equal(after, fresh)
    assert np.array_equal(switched, started)
    assert np.abs(switched[:, 1:4] - kept[:, 1:4]).max() > 1e-3 * A_REF


@pytest.mark.parametrize("what", sorted(SWITCHED_ON))
def test_switching_on_jumpin_or_friction_between_runs_resets_the_history(tmp_path, what):
    """One input: run 330; pair_coeff adds jump-in adhesion or friction; the
    next run warns once and starts every contact afresh (exactly the fresh
    run), while the same input without the switch keeps dmax."""
    scene, dt = stuck_pair()
    coeff = f"{REFERENCE.pair_coeff()} {SWITCHED_ON[what]}"
    tail = ["run 0", LOCAL_DUMP.format("after.{}"), "run 300", STATE.format("final.{}"), ""]
    (tmp_path / "in.switch").write_text("\n".join(
        [scene, "run 330", LOCAL_DUMP.format("before.dump"), "write_data switch.data",
         f"pair_coeff * * {coeff}"] + [t.format("switch") for t in tail]))
    (tmp_path / "in.kept").write_text("\n".join(
        [scene, "run 330"] + [t.format("kept") for t in tail]))
    out_switch = run_lammps(["-in", "in.switch"], tmp_path)
    run_lammps(["-in", "in.kept"], tmp_path)
    check_reset(tmp_path, out_switch, coeff, dt, "final.kept")


def test_restart_layout_holds_for_the_first_run_only(tmp_path):
    """A restart written without friction is read; its first run continues the
    stored history (pair/local dmax as written); then pair_coeff switches
    friction on, and the next run resets the history with the warning, as
    in one input (before, it stopped with the restart-layout error meant for
    the first run only)."""
    scene, dt = stuck_pair()
    coeff = f"{REFERENCE.pair_coeff()} {SWITCHED_ON['friction']}"
    (tmp_path / "in.write").write_text("\n".join([
        scene, "run 230", LOCAL_DUMP.format("written.dump"), "write_restart pair.restart",
        "run 100", STATE.format("final.kept"), "run 300", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        "read_restart pair.restart", "comm_modify vel yes", "neighbor 1e-4 bin",
        "fix 1 all nve/sphere", "compute pl all pair/local p1 p2 p3 p4",
        "compute pid all property/local patom1 patom2", "run 0",
        LOCAL_DUMP.format("read.dump"), "run 100", LOCAL_DUMP.format("before.dump"),
        "write_data switch.data", f"pair_coeff * * {coeff}", "run 0",
        LOCAL_DUMP.format("after.switch"), "run 300", STATE.format("final.switch"), ""]))
    run_lammps(["-in", "in.write"], tmp_path)
    out_read = run_lammps(["-in", "in.read"], tmp_path)
    written, read = (local_dump(tmp_path / f"{t}.dump")[(1, 2)] for t in ("written", "read"))
    assert np.array_equal(written, read)
    # the kept run: the writer continued to step 330 + 300 without the switch
    (tmp_path / "in.kept").write_text("\n".join([
        scene, "run 330", "run 0", "run 300", STATE.format("final.kept"), ""]))
    run_lammps(["-in", "in.kept"], tmp_path)
    check_reset(tmp_path, out_read, coeff, dt, "final.kept")


@pytest.mark.parametrize("what, slot", [("friction", "tangential"), ("jump-in", "jump-in")])
def test_first_run_after_read_restart_needs_the_layout_the_file_holds(tmp_path, what, slot):
    """The history read from a restart file has the file's layout: a first run
    whose coefficients need a slot the file lacks (friction's xi, jump-in's
    touched) cannot give it a meaning and stops with an error naming the slot
    (docs/model.md sec. 3.1)."""
    scene, _ = stuck_pair()
    (tmp_path / "in.write").write_text(scene + "\nrun 230\nwrite_restart pair.restart\n")
    run_lammps(["-in", "in.write"], tmp_path)
    message = lammps_error(
        f"pair_coeff * * {REFERENCE.pair_coeff()} {SWITCHED_ON[what]}\nrun 0",
        preamble=f"read_restart {tmp_path / 'pair.restart'}\ncomm_modify vel yes\n"
                 "fix 1 all nve/sphere\n")
    assert f"the restart file keeps no {slot} history" in message, message
