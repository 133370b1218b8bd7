"""The inner loop under the takeoff and landing module's ground command: every finite channel
replaces the law's, NaN keeps it; all flight channels given: the law rests."""
import math

from autoflight_common.state import ActuatorCommand
from inner_loop_node.step import override

NAN = math.nan


def test_override_replaces_finite_channels_only():
    law = ActuatorCommand(-0.05, 0.01, 0.002, 0.4, 0.4)
    g = {'elevator': NAN, 'aileron': NAN, 'rudder': NAN, 'throttle_left': 1.0,
         'throttle_right': 1.0, 'flaps': 0.5, 'brake_left': NAN, 'brake_right': NAN,
         'nose_wheel': NAN}
    out = override(law, g)
    assert (out.elevator, out.aileron, out.rudder) == (law.elevator, law.aileron, law.rudder)
    assert (out.throttle_left, out.throttle_right, out.flaps) == (1.0, 1.0, 0.5)
    assert (out.brake_left, out.brake_right, out.nose_wheel) == (0.0, 0.0, 0.0)


def test_override_of_every_channel():
    g = dict(elevator=-0.1, aileron=0.02, rudder=0.03, throttle_left=0.0, throttle_right=0.0,
             flaps=1.0, brake_left=0.7, brake_right=0.6, nose_wheel=-0.05)
    out = override(ActuatorCommand(), g)
    assert out.values() + out.ground_values() == [g[k] for k in (
        'elevator', 'aileron', 'rudder', 'throttle_left', 'throttle_right', 'flaps',
        'brake_left', 'brake_right', 'nose_wheel')]
