"""The takeoff and landing metrics from the full-rate columns (synthetic flights) and their
campaign columns."""
import math

from autoflight_bringup.campaign.run import flatten_metrics
from autoflight_bringup.landing_metrics import flight_takeoff_landing

RWY = {'north_m': 0.0, 'east_m': 0.0, 'elevation_m': 500.0, 'heading_deg': 90.0,
       'length_m': 1500.0, 'width_m': 30.0}


def _full(rows):
    keys = ('t_s', 'mode', 'north_m', 'east_m', 'alt_m', 'airspeed_kt', 'vs_mps', 'theta_deg',
            'phi_deg', 'psi_deg', 'strut_nose_m', 'strut_left_m', 'strut_right_m')
    return {k: [r[i] for r in rows] for i, k in enumerate(keys)}


def test_a_landing_to_a_stop_and_a_takeoff():
    # heading 090: along-track is east, cross-track (right) is south (-north)
    rows = []
    for k in range(40):                      # approach and flare, in the air
        rows.append((k * 0.1, 'approach' if k < 30 else 'flare', -1.0, -200.0 + 10 * k, 510.0,
                     75.0, -3.0, 3.0, 1.0, 92.0, 0.0, 0.0, 0.0))
    rows.append((4.0, 'flare', -1.0, 300.0, 501.0, 72.0, -0.4, 4.0, -2.0, 91.0, 0.0, 0.01, 0.0))
    for k in range(1, 20):                   # rollout to a stop
        rows.append((4.0 + k * 0.1, 'rollout' if k < 19 else 'stopped', 1.5, 300.0 + 10 * k,
                     501.0, 60.0, 0.0, 1.0, 0.0, 90.0, 0.05, 0.05, 0.05))
    out = flight_takeoff_landing(_full(rows), {'landing': RWY})
    (ld,) = out['landings']
    assert ld['touched_down'] and not ld['go_around']
    assert math.isclose(ld['touchdown_along_m'], 300.0)
    assert math.isclose(ld['touchdown_centreline_m'], 1.0)
    assert ld['touchdown_sink_mps'] == 0.4 and ld['touchdown_bank_deg'] == -2.0
    assert math.isclose(ld['touchdown_heading_rel_deg'], 1.0)
    assert ld['stopped'] and ld['stopped_on_runway']
    assert math.isclose(ld['stop_distance_m'], 190.0)
    assert math.isclose(ld['rollout_max_abs_centreline_m'], 1.5)
    row = flatten_metrics({'landings': [{'go_around': True}, ld]})
    assert row['landing.touchdown_along_m'] == ld['touchdown_along_m']
    assert row['landing.go_arounds'] == 1.0


def test_a_go_around_and_a_plant_without_gear():
    rows = [(k * 0.1, 'approach' if k < 10 else 'go_around', 0.0, -800.0 + 10 * k, 560.0, 80.0,
             -3.0, 3.0, 0.0, 90.0, math.nan, math.nan, math.nan) for k in range(20)]
    (ld,) = flight_takeoff_landing(_full(rows), {'landing': RWY})['landings']
    assert ld['go_around'] and not ld['touched_down']
    assert math.isclose(ld['go_around_height_m'], 60.0)
    rows = [(k * 0.1, 'takeoff_roll', 0.0, 10.0 * k, 501.0, 3.0 * k, 0.0, 0.0, 0.0, 90.0,
             math.nan, math.nan, math.nan) for k in range(5)]
    (to,) = flight_takeoff_landing(_full(rows), {'takeoff': RWY})['takeoffs']
    assert to['lifted_off'] is False
