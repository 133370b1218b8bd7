"""TEMPORARY (until traj_gen_node.mission's translation is merged, issue 16): a minimal private
translation of NAV_WAYPOINT items only, for the link's tests.  ``install(monkeypatch)`` puts it
in place of ``mission.items_to_plan`` / ``plan_to_items`` while those raise
NotImplementedError, and leaves the real ones alone once they exist.  Not used by any node."""
from autoflight_common.geodesy import LocalFrame
from traj_gen_node import mission

REL = (3, 6)           # MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT): z above home
GLOBAL = (0, 5)        # MAV_FRAME_GLOBAL(_INT): z MSL
NAV_WAYPOINT = 16


def items_to_plan(items, home, *, name='mission', source='<mission>', airborne=False,
                  airspeed_kt=None, terrain_alt_m=None):
    problems = []
    wps = []
    for it in items:
        if it.command != NAV_WAYPOINT:
            problems.append(f'item {it.seq}: command {it.command} not supported (temporary '
                            'translation: NAV_WAYPOINT only)')
            continue
        if it.frame not in REL + GLOBAL:
            problems.append(f'item {it.seq}: frame {it.frame} not supported')
            continue
        alt = it.z + (home.alt_m if it.frame in REL else 0.0)
        wps.append({'lat_deg': it.x, 'lon_deg': it.y, 'alt_m': alt})
    if len(items) < 2:
        problems.append(f'{len(items)} item(s): a mission needs two or more waypoints')
    if problems:
        raise mission.MissionError(problems, source)
    plan = {'name': name, 'origin': {'lat_deg': home.lat_deg, 'lon_deg': home.lon_deg,
                                     'alt_m': home.alt_m},
            'waypoints': wps}
    if airspeed_kt is not None:
        plan['airspeed_kt'] = airspeed_kt
    return plan, []


def plan_to_items(plan):
    o = plan['origin']
    home = mission.Home(o['lat_deg'], o['lon_deg'], o.get('alt_m', 0.0))
    ned = LocalFrame(home.lat_deg, home.lon_deg, 0.0)
    items = []
    for i, w in enumerate(plan['waypoints']):
        lat, lon = (w['lat_deg'], w['lon_deg']) if 'lat_deg' in w else \
            ned.to_geodetic(w['north_m'], w['east_m'], 0.0)[:2]
        items.append(mission.MissionItem(seq=i, frame=REL[0], command=NAV_WAYPOINT,
                                         x=float(lat), y=float(lon), z=w['alt_m'] - home.alt_m))
    return home, items


def _missing():
    try:
        mission.items_to_plan([], mission.Home(0.0, 0.0, 0.0))
    except NotImplementedError:
        return True
    except Exception:
        return False
    return False


def install(monkeypatch):
    """Patch the temporary translation in while the real one is missing; True if patched."""
    if not _missing():
        return False
    monkeypatch.setattr(mission, 'items_to_plan', items_to_plan)
    monkeypatch.setattr(mission, 'plan_to_items', plan_to_items)
    return True
