"""The trajectory generation's parameters: :class:`GeneratorConfig`, read by the planning
(planner.py), the footpoint speed (outputs.py) and the plan check (``planner.min_leg_fn``)."""
from dataclasses import dataclass


@dataclass
class GeneratorConfig:
    """Parameters of the trajectory generation (SI unless the name says otherwise).

    turn_rate_dps          design turn rate of fly-by/fly-over turns and loiters (paper: 5)
    roll_rate_max_dps      roll-rate limit of the inner loop (clothoid length)
    roll_time_constant_s   roll-mode time constant tau of the inner loop
    clothoid_tau_factor    k_tau: the bank builds over at least k_tau * tau (default 3, i.e.
                           about 95 % of a first-order step response)
    max_gamma_dot_dps      limit of the flight-path-angle rate in the vertical blends; None:
                           use max_vert_accel_g instead
    max_vert_accel_g       vertical acceleration of the blends (h'' = a g / V^2)
    max_descent_deg        steepest descent angle (None: max_climb_deg); speed is held by thrust,
                           so a descent should not be steeper than the idle glide
    max_climb_deg          steepest flight-path angle of a climb/descent on a leg (longer
                           climbs run on into the following manoeuvre)
    flyover_intercept_deg  largest intercept angle of the fly-over rejoin
    min_radius_factor      a fly-by radius may be shrunk to this fraction to fit a short leg
    max_flyby_turn_deg     larger course changes at fly-by waypoints are flown as fly-over
    default_loiter_turns   turns of a loiter with neither turns nor duration_s
    min_denominator        lower bound of the footpoint-speed denominator (1 - kappa dy ...)
    """
    turn_rate_dps: float = 5.0
    roll_rate_max_dps: float = 15.0
    roll_time_constant_s: float = 1.0
    clothoid_tau_factor: float = 3.0
    max_gamma_dot_dps: float = None
    max_vert_accel_g: float = 0.05
    max_climb_deg: float = 10.0
    max_descent_deg: float = None
    g: float = 9.80665
    flyover_intercept_deg: float = 45.0
    min_radius_factor: float = 0.5
    max_flyby_turn_deg: float = 170.0
    default_loiter_turns: float = 2.0
    min_denominator: float = 0.1
