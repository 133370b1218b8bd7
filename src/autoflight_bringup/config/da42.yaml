# DA42-class light twin: configuration of the auto-flight graph.
# Sources and derivations of every number: docs/plant.md.
plant_sim_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    rate_hz: 100.0                # plant step 0.01 s (RK4)
    aircraft:
      # --- mass and geometry (DA42 NG AFM 1.4; inertias: Roskam radii of gyration, docs/plant.md)
      mass_kg: 1700.0             # nominal mass (MTOW 1785 kg)
      mass_max_kg: 1785.0
      wing_area_m2: 16.29
      span_m: 13.42
      mac_m: 1.271
      length_m: 8.56
      Ixx_kgm2: 4784.0            # m (Rx_bar b / 2)^2, Rx_bar = 0.25
      Iyy_kgm2: 3189.0            # m (Ry_bar L / 2)^2, Ry_bar = 0.32
      Izz_kgm2: 7808.0            # m (Rz_bar (b + L) / 4)^2, Rz_bar = 0.39
      Ixz_kgm2: 0.0
      # --- lift [1/rad]
      CL0: 0.30
      CL_alpha: 5.45
      CL_q: 4.7
      CL_alphadot: 1.1
      CL_de: 0.28
      alpha_stall_deg: 17.0       # sigmoid centre; CLmax 1.656 at alpha 15.0 deg
      stall_sharpness: 80.0       # M [1/rad]
      CL_poststall: 1.0
      # --- drag
      CD0: 0.026
      oswald_e: 0.73
      CD_beta2: 0.30
      CD_de2: 0.10
      CD_poststall: 1.5
      # --- side force [1/rad]
      CY_beta: -0.57
      CY_p: -0.08
      CY_r: 0.28
      CY_dr: 0.21
      # --- rolling moment [1/rad]
      Cl_beta: -0.11
      Cl_p: -0.60
      Cl_r: 0.03
      Cl_r_CL: 0.20
      Cl_da: 0.15
      Cl_dr: 0.017
      # --- pitching moment [1/rad]
      Cm0: 0.05
      Cm_alpha: -0.95
      Cm_q: -20.6
      Cm_alphadot: -4.3
      Cm_de: -1.11
      # --- yawing moment [1/rad]
      Cn_beta: 0.10
      Cn_p: -0.01
      Cn_p_CL: -0.08
      Cn_r: -0.15
      Cn_da: -0.015
      Cn_dr: -0.074
      # --- propulsion, per engine (Austro AE300, MT 3-blade constant-speed propeller)
      engine_power_max_w: 123500.0
      prop_efficiency: 0.80
      prop_v_static_mps: 30.0     # static thrust 0.8 * 123.5 kW / 30 m/s = 3.29 kN
      engine_tau_s: 0.7
      engine_arm_y_m: 1.6
      engine_critical_alt_m: 1500.0
      power_lapse_exponent: 1.0
      # --- actuators (ACE / ECU)
      servo_omega_radps: 28.0
      servo_zeta: 0.7
      surface_rate_max_dps: 60.0
      elevator_min_deg: -15.5     # trailing edge up (AFM: full up 15.5 deg)
      elevator_max_deg: 13.0      # trailing edge down
      aileron_max_deg: 20.0
      rudder_max_deg: 25.0
      throttle_rate_max_ps: 0.5
      throttle_lever_gain_ps: 20.0
      # --- flaps (DA42 AFM: UP 0 / APP 20 / LDG 42 deg; increments at LDG estimated, docs/plant.md)
      flap_app_deg: 20.0
      flap_ldg_deg: 42.0
      flap_travel_s: 8.0          # UP -> LDG (estimated: "several seconds")
      flap_gain_ps: 10.0
      dCL_flap: 0.525             # sized for the AFM stall speeds (docs/plant.md "Ground contact")
      dCD_flap: 0.060
      dCm_flap: -0.06
      dalpha_stall_flap_deg: -2.0
      # --- landing gear (DA42 NG AFM 1.4: track 2.95 m, wheelbase 1.735 m; CG position estimated)
      gear_nose_x_m: 1.530        # nose share of the weight 0.205 / 1.735 = 11.8 %
      gear_main_x_m: -0.205
      gear_main_y_m: 1.475
      gear_z_m: 1.05              # extended contact points below the CG (estimated)
      gear_freq_hz: 2.0           # static compression g / (2 pi f)^2 = 6.2 cm
      gear_damping_ratio: 0.6
      gear_damping_ramp_m: 0.02  # damping fades in over the first 2 cm (continuous force at touchdown)
      tyre_mu_roll: 0.025
      tyre_mu_brake: 0.45
      tyre_mu_side: 0.7
      tyre_v_ref_mps: 0.1
      tyre_v_side_ref_mps: 0.2
      nose_wheel_max_deg: 30.0    # DA42: nose-wheel steering +-30 deg
      nose_wheel_rate_dps: 40.0
      nose_wheel_gain_ps: 10.0
    initial:                      # where the plant starts, trimmed straight and level
      airspeed_kt: 90.0           # calibrated airspeed
      alt_m: 1000.0
      north_m: 0.0
      east_m: 0.0
      heading_deg: 0.0
      mass_kg: 1700.0
    wind:
      speed_kt: 0.0
      from_deg: 0.0
      turbulence: none            # none | light | moderate | severe (Dryden, MIL-F-8785C)
      seed: 0
    origin: {lat_deg: 48.25, lon_deg: 11.65}
    resend_timeout_s: 0.5         # wall time without an answer before the state is re-sent
    min_state_subscribers: 1
    max_sim_s: 0.0                # 0: run until stopped

inner_loop_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    rate_hz: 100.0
    limits:                       # surface limits [rad] = the plant's actuator limits
      elevator_min: -0.2705       # -15.5 deg
      elevator_max: 0.2269        # +13 deg
      aileron_max: 0.3491         # 20 deg
      rudder_max: 0.4363          # 25 deg
      throttle_min: 0.0
      throttle_max: 1.0
    # schedule: generated into da42_inner_loop.yaml by `autoflight design-inner-loop`

autopilot_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    cas_cmd_kt: 90.0
    autothrust:                   # PI on CAS [throttle per m/s], from the linear speed dynamics at 90 kt
      kp: 0.274                   # (omega 0.3 rad/s, zeta 0.9; docs/inner_loop.md)
      ki: 0.0466
      throttle_min: 0.0
      throttle_max: 1.0
      rate_limit_ps: 0.5
      k_gamma_ff: 4.84            # throttle per unit sin(gamma_K) at v_ref: g / (dVdot/dthrottle) from the
      v_ref_mps: 46.3             # linearization at 90 kt (2.03 m/s^2 per unit throttle); thrust ~ P/V

cmd_transform_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    limits:
      bank_max_rad: 0.6109        # 35 deg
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
    airspeed_limits_kt: [70.0, 170.0]   # plan airspeed: above 1.1 V_S, below V_NO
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
    # dob_y_tau_s: lateral disturbance observer on the measured f_y,K (docs/ndi.md 5b; 0 = off)
    ndi: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 35.0, nz_min: 0.0, nz_max: 2.0, lead_y_s: 1.0, dob_y_tau_s: 0.5}
    pd: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 35.0, nz_min: 0.0, nz_max: 2.0}
    # l1/npfg: the published defaults (docs/baselines.md), declared so they can be tuned at run time
    l1: {period_s: 17.0, damping: 0.75, xtrack_i_gain: 0.02, bank_max_deg: 35.0}   # ArduPilot
    npfg: {period_s: 10.0, damping: 0.7, roll_time_constant_s: 1.0, bank_max_deg: 35.0}   # PX4; roll tc: the designed roll pole
    ndi_i: {omega_y: 0.23, omega_z: 0.45, dchi_max_deg: 60.0, bank_max_deg: 35.0, nz_min: 0.0, nz_max: 2.0, lead_y_s: 1.0}

system_automation_node:
  ros__parameters:
    outer_rate_hz: 100.0          # the outer loops' rate, the same in every node (docs/architecture.md#rates)
    engage: waypoint_nav          # the mode engaged at the first stamp (autoflight fly: the plan)
    modes:                        # docs/modes.md
      recover_after_s: 2.0        # validity must last this long before a failsafe is left
      alt_limits_m: [100.0, 6000.0]
      airspeed_limits_kt: [70.0, 170.0]
    # signals: per-signal overrides of the input monitor (system_automation_node/step.py SIGNALS)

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
