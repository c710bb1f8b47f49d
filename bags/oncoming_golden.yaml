# Written by python -m pcpg_sim.replay --regenerate-golden: config/oncoming.yaml with planner.time_budget 10.0 s.
/**:
  ros__parameters:
    planner:
      dt: 0.5
      horizon_steps: 4
      accel_max: 3.0
      comfort_distance: 15.0
      delta: 1.0
      q_lat: 0.1
      q_lon: 0.0
      r_lon: 1.0
      r_lat: 0.05
      edge_weight: 20.0
      edge_margin: 1.0
      theta_ego: 1.0
      ego_desired_speed: 5.0
      assumed_theta: 1.0
      assumed_speed_mode: fixed
      assumed_desired_speed: 5.0
      safe_distance: 4.0
      k1: 2.94
      k2: 2.94
      reach_set: jerk
      reach_scale: 1.0
      enforce_k2: true
      safety_substeps: 4
      seeds: 24
      local_solves: 2
      nash_screen_points: 7
      max_iter: 40
      time_budget: 10.0
      omega_filter_tau: 1.0
      pcca_l0: 1.0
      pcca_l1: 2.0
      pcca_q_pos: 0.1
      pcca_q_speed: 1.0
      pcca_r_accel: 1.0
      pcca_qp_solver: qrqp
      footprint_circles: 1
      footprint_margin: 0.5
      hard_brake: 0.0
    scenario:
      duration: 15.0
      speed: 5.0
      initial_gap: 60.0
      offset_min: 0.2
      offset_max: 2.0
      theta_min: 1.0
      theta_max: 10.0
      jerk_limit: 2.94
      obs_noise_pos: 0.0
      obs_noise_vel: 0.0
