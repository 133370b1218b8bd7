# Cessna 172P (JSBSim c172p): configuration of the auto-flight graph with the JSBSim plant backend.
# Plant: JSBSim aircraft/c172p (docs/plants.md); limits read from its FCS XML.
plant_sim_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    rate_hz: 100.0                # plant step 0.01 s (JSBSim integration dt = 0.01 s / substeps)
    backend: jsbsim
    jsbsim:
      aircraft: c172p
      substeps: 1
      turbulence: project         # project (WindModel Dryden gusts fed as wind) | jsbsim (MIL-spec, turb-type 3)
      advance_cmd_norm: 1.0       # constant-speed propellers (c310): governed rpm 700 + 2000 * advance
      mixture_cmd_norm: 1.0
      servo_omega_radps: 28.0     # project servo model in front of JSBSim's (instantaneous) FCS
      servo_zeta: 0.7
      surface_rate_max_dps: 60.0
      throttle_rate_max_ps: 0.5
      throttle_lever_gain_ps: 20.0
    initial:                      # where the plant starts, trimmed straight and level (trim_jsbsim)
      airspeed_kt: 90.0           # calibrated airspeed
      alt_m: 1000.0
      north_m: 0.0
      east_m: 0.0
      heading_deg: 0.0
      # mass_kg: (default: the JSBSim file's loading; set to change point mass 0)
    wind:
      speed_kt: 0.0
      from_deg: 0.0
      turbulence: none            # none | light | moderate | severe
      seed: 0
    origin: {lat_deg: 48.25, lon_deg: 11.65}
    resend_timeout_s: 0.5
    min_state_subscribers: 1
    max_sim_s: 0.0

inner_loop_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    rate_hz: 100.0
    design_speeds_kt: [60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0]   # gain-schedule points of `autoflight design-inner-loop`
    limits:                       # surface limits [rad] = JSBSim c172p FCS (deg x 0.01745)
      elevator_min: -0.4886       # -28 deg (trailing edge up)
      elevator_max: 0.40135       # +23 deg
      aileron_max: 0.26175        # 15 deg (FCS: -20/+15; the smaller side)
      rudder_max: 0.2792          # 16 deg
      throttle_min: 0.0
      throttle_max: 1.0
    # schedule: generated into c172p_inner_loop.yaml by `autoflight design-inner-loop`

autopilot_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    energy_protection: {accel_per_throttle_mps2: 4.53, v_ref_mps: 48.6, v_s_kt: 51.0, v_no_kt: 127.0, v_lo_takeoff_landing_kt: 50.0}   # C172P POH (approx., KCAS): V_S clean, V_NO; takeoff/landing: 1.1 V_S flaps 10 (~46 KCAS)
    cas_cmd_kt: 90.0
    autothrust:                   # PI on CAS [throttle per m/s] from the JSBSim model's linear speed dynamics
      kp: 0.118                   # (omega 0.3 rad/s, zeta 0.9), printed by `autoflight design-inner-loop --aircraft c172p`
      ki: 0.0208
      throttle_min: 0.0
      throttle_max: 1.0
      rate_limit_ps: 0.5
      k_gamma_ff: 2.16            # g / (dVdot/dthrottle) = g / 4.53 m/s^2 at the design speed
      v_ref_mps: 48.6

cmd_transform_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    limits:
      bank_max_rad: 0.5236        # 30.0 deg
      nz_min: 0.0
      nz_max: 2.5

step_command_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    step: {axis: roll, amplitude: 30.0, t_step_s: 2.0, t_back_s: 27.0}

traj_gen_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    plan_file: ''                 # set by `autoflight fly` (or -p plan_file:=... by hand)
    airspeed_limits_kt: [60.0, 120.0]   # V_S clean ~48 KCAS (POH, 2400 lb); V_NO 127 KIAS; 5 deg/s at 90 kt needs 22 deg bank
    max_climb_gradient: 0.10      # steepest climb between waypoints a plan may ask (autoflight fly --max-gradient)
    max_descent_gradient: 0.10    # the same for descents
    min_height_agl_m: 30.0        # lowest height of a plan (and of a flight) above its ground elevation origin.alt_m
    generator:
      turn_rate_dps: 5.0          # paper Sect. 2.1
      roll_rate_max_dps: 15.0     # inner-loop roll-rate limit used for the clothoid length
      roll_time_constant_s: 1.0   # the designed roll-angle pole at -1 rad/s
      clothoid_tau_factor: 3.0
      max_vert_accel_g: 0.05
      max_climb_deg: 5.0          # steepest planned climb (max. climb at 90 kt is about 8 deg)
      max_descent_deg: 3.0        # steepest planned descent: the idle glide at 90 kt is about 3.6 deg

traj_ctrl_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    variant: ndi                  # ndi | pd | ndi_i | l1 | npfg
    gamma_min_deg: -8.0           # permissible flight-path angles (until the auto-flight node sends them)
    gamma_max_deg: 8.0
    # paper Sect. 4: omega_y 0.23, omega_z 0.45 for NDI and the linear PD alike; |dchi| <= 60 deg in G.
    # lead_y_s: inner-loop lag compensation of the curvature feedforward (beyond the paper; 0 = as
    # printed): the time constant of the designed roll-angle response (spiral pole at -1 rad/s).
    ndi: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 30.0, nz_min: 0.0, nz_max: 2.0, lead_y_s: 1.0, dob_y_tau_s: 0.5, dob_y_model_s: [1.0, 0.16]}   # dob: docs/ndi.md 5b; M(s): spiral pole -1, this aircraft's roll mode (docs/plants.md)
    pd: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 30.0, nz_min: 0.0, nz_max: 2.0}
    # l1/npfg: the published defaults (docs/baselines.md), declared so they can be tuned at run time
    l1: {period_s: 17.0, damping: 0.75, xtrack_i_gain: 0.02, bank_max_deg: 30.0}   # ArduPilot
    npfg: {period_s: 10.0, damping: 0.7, roll_time_constant_s: 1.0, bank_max_deg: 30.0}   # PX4; roll tc: the designed roll pole
    ndi_i: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 30.0, nz_min: 0.0, nz_max: 2.0, lead_y_s: 1.0}

system_automation_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    engage: waypoint_nav          # the mode engaged at the first stamp (autoflight fly: the plan)
    modes:                        # docs/modes.md
      recover_after_s: 2.0        # validity must last this long before a failsafe is left
      alt_limits_m: [100.0, 6000.0]
      airspeed_limits_kt: [60.0, 120.0]   # airspeed targets accepted: = traj_gen_node's (V_S clean ~51 KCAS, V_NO 127 KIAS)
    # signals: per-signal overrides of the input monitor (system_automation_node/step.py SIGNALS)

takeoff_landing_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    cg_height_m: 1.33             # the JSBSim c172p's CG above the ground at rest (trim_jsbsim_on_ground)
    go_around:
      rotation_lead_s: 0.5        # the c172p lifts off ~0.5 s after the rotation starts (DA42 default 1.5 s)
    aircraft:                     # the plan check's estimates and the blocks' speed defaults (docs/takeoff_landing.md#jsbsim-c172p)
      mass_kg: 1089.0             # 2400 lb max. takeoff weight (C172P POH, approx.; the JSBSim file's loading: 853 kg)
      wing_area_m2: 16.17         # 174 ft^2
      aspect_ratio: 7.52          # 36.1 ft span
      power_w: 119300.0          # 160 hp (O-320-D2J)
      prop_eta: 0.75              # fixed-pitch propeller (estimate)
      static_thrust_n: 2600.0     # estimate
      cd0: 0.032                  # fixed gear (estimate)
      oswald: 0.75                # estimate
      mu_roll: 0.04
      cl_ground: 0.4
      cl_max: 1.57                # V_S clean ~51 KCAS at 2400 lb (POH, approx.)
      cl_max_ldg: 2.1             # V_S0 flaps 30 ~44 KCAS at 2400 lb (POH, approx.)
      rotation_airspeed_kt: 55.0  # C172P POH: rotate ~55 KIAS (approx.)
      climb_airspeed_kt: 74.0     # V_y ~74 KIAS at sea level (POH, approx.)
      approach_airspeed_kt: 65.0  # approach flaps 30 ~60-70 KIAS (POH, approx.)

sensors_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    # what the sensors measure of the plant's truth: docs/sensors.md has the model equations and
    # the source of every number (nominal: GA-grade AHRS/ADC/GNSS; degraded: low-cost grade)
    profile: nominal              # nominal | degraded (autoflight fly --sensors)
    seed: 0
    rate_hz: 100.0                # = plant_sim_node.rate_hz
    gnss_rate_hz: 10.0            # = navigation_node.gnss_rate_hz (the degraded profile runs at 5)
    origin: {lat_deg: 48.25, lon_deg: 11.65}   # = plant_sim_node.origin
    earth_field_ned_nT: [20955.0, 1573.0, 44078.0]   # WMM2025, 48.25 N 11.65 E, 0 km, 2026.0
    nominal:
      imu:
        gyro_noise_density: 7.56e-05        # rad/s/sqrt(Hz) (ARW 0.26 deg/sqrt(h))
        gyro_bias_instability: 2.47e-05     # rad/s (5.1 deg/h)
        gyro_bias_tau_s: 300.0              # s
        gyro_turn_on_bias: 0.000873         # rad/s (0.05 deg/s)
        gyro_scale_factor: 0.003            # -
        accel_noise_density: 0.000483       # m/s^2/sqrt(Hz) (VRW 0.029 m/s/sqrt(h))
        accel_bias_instability: 0.000981    # m/s^2 (0.1 mg)
        accel_bias_tau_s: 300.0             # s
        accel_turn_on_bias: 0.0196          # m/s^2 (2 mg)
        accel_scale_factor: 0.001           # -
        misalignment_rad: 0.00087           # rad (0.05 deg)
      gnss:
        latency_s: 0.1                      # s
        pos_gm_sigma_h_m: 0.6               # m
        pos_gm_sigma_v_m: 1.0               # m
        pos_gm_tau_s: 300.0                 # s
        pos_white_sigma_h_m: 0.3            # m
        pos_white_sigma_v_m: 0.5            # m
        vel_sigma_h_mps: 0.08               # m/s
        vel_sigma_v_mps: 0.15               # m/s
        outage_rate_per_h: 0.0              # 1/h
        outage_duration_s: 10.0             # s
      baro:
        noise_sigma_pa: 1.2                 # Pa
        bias_sigma_pa: 20.0                 # Pa
        tau_s: 0.05                         # s
      pitot:
        noise_sigma_pa: 1.0                 # Pa
        bias_sigma_pa: 2.0                  # Pa
        tau_s: 0.1                          # s
      oat:
        noise_sigma_k: 0.05                 # K
        bias_sigma_k: 0.3                   # K
        tau_s: 2.0                          # s
      mag:
        noise_sigma_nT: 100.0               # nT
        hard_iron_nT: [150.0, -100.0, 80.0] # nT
    degraded:
      imu:
        gyro_noise_density: 0.000175        # rad/s/sqrt(Hz) (0.01 deg/s/sqrt(Hz))
        gyro_bias_instability: 9.7e-05      # rad/s (20 deg/h)
        gyro_bias_tau_s: 100.0              # s
        gyro_turn_on_bias: 0.00873          # rad/s (0.5 deg/s)
        gyro_scale_factor: 0.02             # -
        accel_noise_density: 0.00392        # m/s^2/sqrt(Hz) (400 ug/sqrt(Hz))
        accel_bias_instability: 0.0049      # m/s^2 (0.5 mg)
        accel_bias_tau_s: 100.0             # s
        accel_turn_on_bias: 0.196           # m/s^2 (20 mg)
        accel_scale_factor: 0.02            # -
        misalignment_rad: 0.0175            # rad (1 deg)
      gnss:
        latency_s: 0.2                      # s
        pos_gm_sigma_h_m: 3.0               # m
        pos_gm_sigma_v_m: 6.0               # m
        pos_gm_tau_s: 300.0                 # s
        pos_white_sigma_h_m: 1.5            # m
        pos_white_sigma_v_m: 3.0            # m
        vel_sigma_h_mps: 0.25               # m/s
        vel_sigma_v_mps: 0.4                # m/s
        outage_rate_per_h: 2.0              # 1/h
        outage_duration_s: 10.0             # s
      baro:
        noise_sigma_pa: 2.7                 # Pa
        bias_sigma_pa: 100.0                # Pa
        tau_s: 0.1                          # s
      pitot:
        noise_sigma_pa: 5.0                 # Pa
        bias_sigma_pa: 15.0                 # Pa
        tau_s: 0.2                          # s
      oat:
        noise_sigma_k: 0.2                  # K
        bias_sigma_k: 1.0                   # K
        tau_s: 5.0                          # s
      mag:
        noise_sigma_nT: 300.0               # nT
        hard_iron_nT: [1500.0, -900.0, 600.0]  # nT
