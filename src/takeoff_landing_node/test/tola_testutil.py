"""Shared test data: a runway, a plan with both blocks."""
import copy

RUNWAY = {'north_m': 100.0, 'east_m': -50.0, 'elevation_m': 200.0, 'heading_deg': 60.0,
          'length_m': 1500.0, 'width_m': 30.0}
PLAN = {'origin': {'lat_deg': 47.0, 'lon_deg': 15.4, 'alt_m': 200.0},
        'takeoff': {'runway': dict(RUNWAY)},
        'landing': {'runway': dict(RUNWAY)}}


def plan(**over):
    p = copy.deepcopy(PLAN)
    for k, v in over.items():
        p[k] = v
    return p
