"""mesocontact drum: grains in a turning drum of triangles (fix wall/gran/luding ...
mesh ... move rotate).  Checked: the torque the bed exerts on the drum about its axis
balances the weight of the tilted bed, M g x_cm (angular momentum: the bed's own
changes only by the fluctuations of its flow), and cohesion raises the dynamic angle
of repose (Bo = 2 against Bo = 0)."""

import pytest

from mesocontact.scenes.packings.drum import DrumConfig, drum


@pytest.mark.slow
def test_drum_torque_balances_the_weight_and_cohesion_raises_the_angle():
    """150 grains, 0.3 turns of spin-up, 0.3 measured.  The torque balance
    <tau_drum - M g x_cm> / (M g R) is within 0.05 (measured 0.01 for 300 grains over
    0.6 turns: the bed's angular momentum changes only by its flow's fluctuations);
    the dry bed stands at an angle between 20 and 60 degrees (measured 40.8 for the
    default scene), and Bo = 2 stands steeper than Bo = 0 by more than 3 degrees
    (measured: 48.8 at Bo = 1, 61.5 at Bo = 3 in the default scene)."""
    cfg = DrumConfig(n=150, spin_up=0.3, measure=0.3)
    dry, sticky = drum(cfg), drum(cfg, bond=2.0)
    print(f"\ndrum: dry {dry.angle:.2f} +- {dry.angle_std:.2f} deg (torque balance "
          f"{dry.torque_balance:.3g}), Bo 2 {sticky.angle:.2f} +- {sticky.angle_std:.2f} "
          f"deg ({sticky.torque_balance:.3g})")
    for r in (dry, sticky):
        assert abs(r.torque_balance) <= 0.05
        assert not r.carried
    assert 20.0 < dry.angle < 60.0
    assert sticky.angle > dry.angle + 3.0
