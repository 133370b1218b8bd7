"""Where the per-aircraft parameter files and flight plans are, and run-specific overrides."""
import copy
import os
from pathlib import Path

import yaml

from autoflight_common.params import load_yaml_file

PACKAGE = 'autoflight_bringup'
#: the /clock rate of `fly` and `step` graphs (plant_sim_node.clock_rate_hz): node clocks
#: (use_sim_time) advance in 0.1 s steps, the lockstep itself runs on the messages' stamps
SIM_CLOCK_RATE_HZ = 10.0


def share_dir() -> Path:
    """The installed share directory of autoflight_bringup (source tree as a fallback)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except Exception:
        return Path(__file__).resolve().parents[1]


def source_config_dir() -> Path:
    """The source tree's config directory, for tools that write configuration (design)."""
    cands = [Path.cwd() / 'src' / PACKAGE / 'config', Path(__file__).resolve().parents[1] / 'config']
    for c in cands:
        if c.is_dir():
            return c
    return cands[0]


def available_aircraft():
    d = share_dir() / 'config'
    return sorted(p.stem for p in d.glob('*.yaml') if not p.stem.endswith('_inner_loop'))


def aircraft_files(aircraft):
    """[config/<aircraft>.yaml, config/<aircraft>_inner_loop.yaml] (the second if it exists)."""
    d = share_dir() / 'config'
    main = d / f'{aircraft}.yaml'
    if not main.is_file():
        raise ValueError(f'--aircraft: unknown aircraft {aircraft!r} (available: {", ".join(available_aircraft()) or "none"})')
    files = [main]
    gains = d / f'{aircraft}_inner_loop.yaml'
    if gains.is_file():
        files.append(gains)
    return files


def load_node_params(files, node):
    """The merged ros__parameters of one node from a list of parameter files (with the
    ``/**`` sections every node gets, as ROS merges them)."""
    out = {}
    for f in files:
        data = load_yaml_file(f) or {}
        for key in ('/**', node):
            sec = (data.get(key) or {}).get('ros__parameters') or {}
            _deep_update(out, sec)
    return out


def merged_node_params(files, overrides, node):
    """A node's parameters from the parameter files and a run's ``overrides`` ({node: nested
    parameters}, applied last), as the node will see them."""
    out = load_node_params(files, node)
    _deep_update(out, copy.deepcopy(overrides.get(node) or {}))
    return out


def plant_rate_hz(files=()):
    """The plant's rate [Hz] (plant_sim_node ``rate_hz``: one lockstep stamp a step) in a run's
    parameter files, or its declared default where none sets it."""
    from autoflight_common import registry
    plant = load_node_params(files, 'plant_sim_node')
    return float(plant.get('rate_hz', registry.NODES['plant_sim_node'].schema().default('rate_hz')))


def _deep_update(dst, src):
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _deep_update(dst[k], v)
        else:
            dst[k] = v


def write_overrides(path, overrides, sim_time_nodes):
    """Write a run's parameter overrides in ROS 2 params-file format; returns the path."""
    data = {}
    for node, params in overrides.items():
        data.setdefault(node, {'ros__parameters': {}})['ros__parameters'].update(params)
    for node in sim_time_nodes:
        data.setdefault(node, {'ros__parameters': {}})['ros__parameters']['use_sim_time'] = True
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, 'w') as f:
        f.write('# parameter overrides of this run (written by autoflight)\n')
        yaml.safe_dump(data, f, sort_keys=False)
    return path
