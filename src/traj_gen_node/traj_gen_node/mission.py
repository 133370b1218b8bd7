"""MAVLink mission items <-> flight plans (ROS-free): the one translation that both the mission
files (QGroundControl ``.plan``, ``QGC WPL 110``; ``mission_files``) and the ground-station
link's mission protocol (``gcs_link_node``) use.

    plan, warnings = items_to_plan(items, home)   # a plan mapping in the YAML format of
                                                  # docs/flight_plans.md, and what was adapted
    home, items = plan_to_items(plan)             # back (lossless for what MAVLink holds)

Items are :class:`MissionItem` (MISSION_ITEM_INT's fields with x/y in degrees, z in metres in
the item's frame).  Every item or field that is dropped or adapted is one warning string naming
the item (``'item 4 (DO_JUMP): unrolled 2 times'``).  A mission that cannot become a plan raises
:class:`MissionError` with every problem at once (``problems``: one line each).
"""
from dataclasses import dataclass

__all__ = ['MissionItem', 'Home', 'MissionError', 'items_to_plan', 'plan_to_items']


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (MISSION_ITEM_INT, with x = latitude [deg], y = longitude [deg]
    for global frames, z = altitude [m] in ``frame``)."""
    seq: int
    frame: int                 # MAV_FRAME_*
    command: int               # MAV_CMD_*
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1


@dataclass(frozen=True)
class Home:
    """The home position: the plan's origin (alt_m: its ground elevation, m MSL)."""
    lat_deg: float
    lon_deg: float
    alt_m: float


class MissionError(ValueError):
    """A mission that cannot be flown as a plan; ``problems``: every problem, one line each."""

    def __init__(self, problems, source='<mission>'):
        self.problems = [str(p) for p in problems]
        self.source = str(source)
        super().__init__('%s: %s' % (self.source, '; '.join(self.problems)))


def items_to_plan(items, home, *, name='mission', source='<mission>', airborne=False,
                  airspeed_kt=None, terrain_alt_m=None):
    """(plan mapping, warnings) of a list of MissionItem flown from ``home`` (a Home).
    ``airborne``: takeoff and land items are dropped with a warning instead of refused.
    ``terrain_alt_m``: the terrain elevation assumed for terrain frames (default: home's)."""
    raise NotImplementedError('filled in by the mission import work (issue 16)')


def plan_to_items(plan):
    """(Home, [MissionItem]) of a plan mapping (the YAML format) or a FlightPlan."""
    raise NotImplementedError('filled in by the mission import work (issue 16)')
