"""Property-based tests (hypothesis): random message values into the per-step cores the nodes
run.  No exception escapes, and the outputs stay finite and within their limits."""
import math

import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

from autoflight_common.modes import MODES, ModeCommand
from autoflight_common.state import AirData, AircraftState, TrajectoryData

anyf = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                 st.floats(-1e4, 1e4), st.just(0.0))
sane = st.floats(-200.0, 200.0)
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _state(vals):
    pos = np.array(vals[0:3])
    q = np.array(vals[3:7])
    v = np.array(vals[7:10])
    n = np.linalg.norm(q)
    q = q / n if math.isfinite(n) and n > 1e-6 else np.array([1.0, 0.0, 0.0, 0.0])
    return AircraftState(t_s=1.0, pos_ned=pos, quat=q, vel_ned=v, omega_b=np.array(vals[10:13]),
                         f_b=np.array(vals[13:16]))


def _air(vals):
    return AirData(1.0, *vals[:4], 1300.0, 89000.0, 1.1, 281.0)


def _traj(vals):
    return TrajectoryData(1.0, *vals[:13], ref_pos_ned=np.array(vals[13:16]), segment=1,
                          segment_kind='leg')


mode_st = st.builds(ModeCommand, st.sampled_from(MODES),
                    st.one_of(st.none(), st.floats(-10, 10)), st.one_of(st.none(), st.floats(100, 6000)),
                    st.one_of(st.none(), st.floats(36, 87)), st.booleans(), st.booleans(),
                    st.integers(0, 50))


@SETTINGS
@given(st.lists(anyf, min_size=16, max_size=16), st.lists(anyf, min_size=4, max_size=4),
       st.lists(anyf, min_size=16, max_size=16), st.lists(anyf, min_size=3, max_size=3),
       st.lists(st.fixed_dictionaries({'mode': st.sampled_from(MODES + ('nope',)),
                                       'heading_deg': anyf, 'alt_m': anyf}), max_size=2))
def test_system_automation_never_raises(sv, av, tv, u, reqs):
    from system_automation_node.step import SystemAutomationStep
    sa = SystemAutomationStep({})
    for r in reqs:
        sa.request(r)
    for k in range(3):
        mc = sa.step(0.01 * k, _state(sv), _air(av), _traj(tv), tuple(u), True)
        assert mc.mode in MODES
        for x in (mc.heading_rad, mc.alt_m, mc.airspeed_mps):
            assert x is None or math.isfinite(x)


@SETTINGS
@given(mode_st, st.lists(anyf, min_size=3, max_size=3), st.lists(anyf, min_size=3, max_size=3),
       st.lists(sane, min_size=16, max_size=16))
def test_command_selection_and_transformation_stay_within_limits(mc, ut, ua, sv):
    from cmd_transform_node.step import CmdTransformStep
    ct = CmdTransformStep({'limits': {'bank_max_rad': 0.6109, 'nz_min': 0.0, 'nz_max': 2.5}})
    s = _state(sv)
    u = ct.select(mc, tuple(ut), tuple(ua))
    phi, nz = ct.step(s, u)
    assert math.isfinite(phi) and abs(phi) <= 0.6109 + 1e-9
    assert math.isfinite(nz) and 0.0 - 1e-9 <= nz <= 2.5 + 1e-9


@SETTINGS
@given(mode_st, st.lists(anyf, min_size=16, max_size=16), st.lists(anyf, min_size=4, max_size=4))
def test_autopilot_modes_outputs_finite(mc, sv, av):
    from autopilot_node.step import AutopilotStep
    from autoflight_common.state import ActuatorCommand
    ap = AutopilotStep({'cas_cmd_kt': 90.0, 'autothrust': {'kp': 0.27, 'ki': 0.05}})
    act = ActuatorCommand(0.0, 0.0, 0.0, 0.3, 0.3)
    for _ in range(3):
        th, cas, u, gl = ap.step_modes(_state(sv), _air(av), act, mc)
        assert math.isfinite(th) and 0.0 <= th <= 1.0
        assert math.isfinite(u[1]) and math.isfinite(u[2])
        assert all(math.isfinite(g) for g in gl) and gl[0] <= gl[1]


@SETTINGS
@given(st.lists(anyf, min_size=16, max_size=16), st.lists(anyf, min_size=16, max_size=16),
       st.lists(anyf, min_size=2, max_size=2), st.booleans())
def test_trajectory_controller_step_never_raises(sv, tv, gl, active):
    from traj_ctrl_node.step import TrajCtrlStep
    tc = TrajCtrlStep({'variant': 'ndi', 'ndi': {'omega_y': 0.23, 'omega_z': 0.45,
                                                  'lead_y_s': 1.0, 'dob_y_tau_s': 0.5}})
    for k in range(3):
        u = tc.step(10_000_000 * k, _state(sv), None, None, _traj(tv),
                    {'footpoint_speed_mps': 46.0, 'kappa_h': 0.0, 'active': active}, tuple(gl))
        assert len(u) == 3
        if active and math.isfinite(u[1]):
            assert abs(u[1]) < 10 and math.isfinite(u[2])
