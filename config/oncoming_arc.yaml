# Oncoming road on a 60 m arc, 5 m x 2 m cars, road edges (issue 16) -- a ROS 2 parameter
# file.
# Read by pcpg study/sim/run and by the nodes (--ros-args --params-file
# config/oncoming_arc.yaml) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios.oncoming_arc); a bad value is refused with its key and allowed
# range. The reason for every value the paper leaves open is written beside it: the
# planner values this scenario sets carry its own reason.
# Regenerate with: .venv/bin/python tools/render_config.py oncoming_arc > config/oncoming_arc.yaml
/**:
  ros__parameters:
    planner:
      # Sampling time of eq. 33; the paper uses 0.5 s. Unit: s; range [0.01, 2].
      dt: 0.5
      # Horizon T in steps; paper: 2 s at 0.5 s = 4 steps. Unit: -; range [1, 20].
      horizon_steps: 4
      # Box bound on every action component: paper's [-3, 3]. Each component is
      # clipped on its own, so the norm of a planar command reaches sqrt(2) *
      # accel_max (4.24 m/s^2). Unit: m/s^2; range [0.1, 10].
      accel_max: 3.0
      # d_d of eq. 36. 15 m: 1.5 s at the 10 m/s closing speed of the oncoming
      # scenario, so the interaction is felt early enough to swerve at 3 m/s^2. Unit:
      # m; range [0.1, 100].
      comfort_distance: 15.0
      # delta of eq. 36; keeps J_ij finite at contact, caps it at d_d^2/delta per
      # step. Unit: m^2; range [1e-06, 100].
      delta: 1.0
      # Q on lateral deviation from the lane reference: pulls back to the lane centre
      # without dominating a 2 m swerve (0.4 per step against ~4 of J_ij at 6 m).
      # Unit: 1/m^2; range [0, 1000].
      q_lat: 0.1
      # Q on longitudinal position: 0, no agent wants a fixed spot. Unit: 1/m^2; range
      # [0, 1000].
      q_lon: 0.0
      # R on longitudinal speed error (eq. 35): drivers hold their speed and prefer to
      # steer round an obstacle rather than stop, so r_lon > r_lat. Unit: s^2/m^2;
      # range [1e-06, 1000].
      r_lon: 1.0
      # R on lateral speed (eq. 35): small, a 1 m/s lateral drift costs 0.05 per step.
      # Unit: s^2/m^2; range [1e-06, 1000].
      r_lat: 0.05
      # Weight of the road-edge barrier of each agent's own cost, per step, on the
      # squared excess of its lateral offset beyond its corridor (lanes with edges
      # only): 0.5 m beyond costs 5 per step, about J_ij at 6 m, so a swerve may use
      # the margin but not leave the road. Unit: 1/m^2; range [0, 10000].
      edge_weight: 20.0
      # the cover circles' radius: a centre this far inside an edge keeps the 2 m wide
      # car's corners on the road at a heading error up to 7 deg (1.0 + 2.5 sin 7 deg
      # = 1.30 m) Unit: m; range [0, 10].
      edge_margin: 1.3
      # theta_1 of eq. 34: the ego is typical. Unit: -; range [0.001, 1000].
      theta_ego: 1.0
      # The ego's desired speed along its lane (paper: 5). Unit: m/s; range [0, 60].
      ego_desired_speed: 5.0
      # theta the ego assumes for every other agent (paper: 1). Unit: -; range [0.001,
      # 1000].
      assumed_theta: 1.0
      # Desired speed assumed for others: 'fixed' uses assumed_desired_speed (paper's
      # synthetic studies), 'current' their observed speed (naturalistic traffic).
      # Unit: -; range one of fixed, current.
      assumed_speed_mode: "fixed"
      # Desired speed the ego assumes for others in 'fixed' mode (paper: 5 m/s). Unit:
      # m/s; range [0, 60].
      assumed_desired_speed: 5.0
      # d_safe: centre distance below which two 2 m safety circles overlap. Unit: m;
      # range [0, 50].
      safe_distance: 4.0
      # K1 of Theorem 2: 2.94 m/s^3 is the six-sigma highway jerk bound the paper
      # cites (99.9% of jerk within 1.47). Unit: m/s^3; range [0, 100].
      k1: 2.94
      # K2 of Theorem 2, chosen equal to K1 as the paper suggests; enforced in the
      # predictor as a rate limit on the others' predicted actions. Unit: m/s^3; range
      # [0, 100].
      k2: 2.94
      # The others' reachable sets of the corrector (core/safety.py). 'ball': the
      # paper's, every error within C (tau - t + 1) dt of the corrected prediction, C
      # = K1 + K2 (eq. 21). 'jerk': what eq. 19 alone allows, each action within K1
      # (tau - t + 1) dt of the agent's last observed action a*(t-1) (the prediction's
      # own change a+(t) - a+(t-1) is known at t, so K2 need not be bounded), clipped
      # axis by axis by the action box. Unit: -; range one of ball, jerk.
      reach_set: "ball"
      # Factor on the bound the reachable sets rest on (C for 'ball', K1 for 'jerk').
      # 1 is the stated premise; below 1 the ego assumes less of the others than they
      # can do (trade-off studies only). The bound monitor checks the unscaled
      # premise. Unit: -; range [0, 10].
      reach_scale: 1.0
      # Restrict each other agent's predicted action to within K2*dt of its last
      # prediction, so eq. 20 holds by construction. Unit: -; range true/false.
      enforce_k2: true
      # Points per horizon step at which the corrector's safety constraints are
      # checked (linear interpolation between the steps, as the collision metric
      # judges the motion): between two samples the distance can dip below both (by
      # about D^2 / (8 d_safe), D the relative motion; 1 m for a car crossing at 11
      # m/s past d_safe = 4 m with 0.5 s steps); with 4 points D is a quarter and the
      # dip under 0.1 m. 1 checks the steps only (the paper). Unit: -; range [1, 20].
      safety_substeps: 4
      # Random seeds screened per predictor solve besides the warm start. Unit: -;
      # range [0, 10000].
      seeds: 24
      # Best screened seeds refined by the local SQP solver. Unit: -; range [1, 64].
      local_solves: 2
      # Grid points per action axis of the unilateral-deviation screen run after the
      # local solves (0 = off): any agent that gains alone lowers F, so this catches
      # basins the seeds missed. Unit: -; range [0, 51].
      nash_screen_points: 7
      # SQP iteration cap per local solve. Unit: -; range [1, 1000].
      max_iter: 40
      # Wall-time watchdog of one decision. Every decision does its full fixed work,
      # bounded by counts (seeds, local_solves, max_iter, the screens), never by the
      # clock, so the same inputs give the same command on any machine and load; a
      # decision that takes longer than this is reported (diagnostics budget_exceeded,
      # a counter) and its command is used as it is. Unit: s; range [0.0001, 10].
      time_budget: 0.2
      # Time constant of the exponential filter on omega in method 'pcpg-filtered'
      # (gain 1 - exp(-dt/tau) per tick): 1 s (two ticks) averages white observation
      # noise over about three samples while still following a driver's real change of
      # action, which the K1 jerk bound lets grow by at most 2.94 m/s^2 per s. Unit:
      # s; range [0.001, 100].
      omega_filter_tau: 1.0
      # l0 of PCCA's relative-degree-two CBF (eq. 38: h'' + l1 h' + l0 h >= 0, h =
      # |X12|^2 - d_safe^2). The paper takes it from Santillo and Jankovic without a
      # number; l0 = 1, l1 = 2 put a double pole at -1/s: critically damped, and a 1 s
      # time constant is twice dt, so the sampled constraint still acts in time. Unit:
      # 1/s^2; range [0, 100].
      pcca_l0: 1.0
      # l1 of PCCA's CBF (see pcca_l0): 2 l0^(1/2), critically damped. Unit: 1/s;
      # range [0, 100].
      pcca_l1: 2.0
      # PCCA's LQR nominal controller a10: weight on the lateral offset from the lane
      # reference, the same as the game's q_lat so both methods want the same lane.
      # Unit: 1/m^2; range [0, 1000].
      pcca_q_pos: 0.1
      # LQR weight on the speed error, along the lane (to the desired speed) and
      # across it (to 0): the game's r_lon, so the nominal tracks the desired speed.
      # Unit: s^2/m^2; range [0, 1000].
      pcca_q_speed: 1.0
      # LQR weight on the acceleration: equal to pcca_q_speed gives a speed-error gain
      # of about 0.8/s at dt = 0.5 s, a driver's gentle return to speed. Unit:
      # s^4/m^2; range [1e-06, 1000].
      pcca_r_accel: 1.0
      # CasADi conic plugin solving PCCA's QP: 'qrqp' (active set, exact at the
      # solution, bundled) or 'osqp' (operator splitting, approximate). Unit: -; range
      # one of qrqp, osqp.
      pcca_qp_solver: "qrqp"
      # the cover on: three circles of radius 1.30 m cover each 5 m x 2 m car, so the
      # game and the corrector see the cars' length (issue 16) Unit: -; range [1, 9].
      footprint_circles: 3
      # Clearance the corrector keeps between two cars' cover circles when
      # footprint_circles > 1 (the cover's d_safe): 0.5 m, on top of circles that
      # already reach 0.4-0.5 m past a 5 m car's bumpers with n = 3. Unit: m; range
      # [0, 20].
      footprint_margin: 0.5
      # The hardest braking the ego assumes of any other car at any instant, beyond
      # the action box and the jerk bound of Theorem 2 (0: off, the paper's reachable
      # sets). With b > 0 each other's reachable set also holds where braking at b
      # from now puts it, and the ego keeps room to stop (at accel_max after one step)
      # behind where each car ahead of it in its way would stop braking at b
      # (core/safety.py). 6 m/s^2 is a hard emergency stop on dry asphalt. Unit:
      # m/s^2; range [0, 15].
      hard_brake: 0.0
      # the world's cars brake to a standstill and do not back up
      # (scenario.standstill), and the corrector predicts them, and the ego, on that
      # motion. Unit: -; range true/false.
      standstill: true
      # issue 16: never off the road. With the paper's reachable sets the road has no
      # safe strategy at the encounter on some ticks (docs/results.md), and the
      # minimum-loss one left the road in 200/200 runs. Unit: -; range true/false.
      stop_in_lane: true
      # With stop_in_lane: of the corridor's grid actions the fallback takes the one
      # with the most room from the others on their observed lines (their zero-action
      # rollout), its rectangle on the road, ties by the least speed at the horizon's
      # end, and every answer of the corrector keeps the ego's rectangle on the road
      # (core/standstill.py). For a corridor that is the road (Table I's oncoming road
      # with edges, docs/results.md); false: the slowest action, which stops the ego
      # on its own line. Unit: -; range true/false.
      stop_aside: false
    scenario:
      # Run length (paper: 15 s). Unit: s; range [0.5, 600].
      duration: 15.0
      # Initial and desired speed of both cars (paper: 5 m/s); on a 60 m arc it needs
      # 0.42 m/s^2 of lateral acceleration. Unit: m/s; range [0, 40].
      speed: 5.0
      # Initial distance along the ego's centreline (as the straight road's 60 m: the
      # encounter at about 6 s at a 10 m/s closing speed). Unit: m; range [5, 1000].
      initial_gap: 60.0
      # Lower end of the other's line, left of the ego's centreline, ~ U[0.2, 2] (the
      # paper's offset). Unit: m; range [0, 10].
      offset_min: 0.2
      # Upper end of the lateral offset (paper). Unit: m; range [0, 10].
      offset_max: 2.0
      # Lower end of theta2 ~ U[1, 10]. Unit: -; range [0.001, 1000].
      theta_min: 1.0
      # Upper end of theta2 (paper). Unit: -; range [0.001, 1000].
      theta_max: 10.0
      # How fast a simulated human may change its action: K1's six-sigma highway jerk.
      # The decision makers are human drivers, and humans are jerk-limited. Unit:
      # m/s^3; range [0, 1000].
      jerk_limit: 2.94
      # Std of the Gaussian noise on every position the ego observes of the other
      # vehicle (each axis, each tick; 0 = exact, the paper's setting). The ego's own
      # state stays exact: noise models the perception of others. Unit: m; range [0,
      # 10].
      obs_noise_pos: 0.0
      # Std of the Gaussian noise on every velocity the ego observes of the others
      # (each axis, each tick; 0 = exact). Unit: m/s; range [0, 10].
      obs_noise_vel: 0.0
      # Radius of the ego's lane centreline (issue 16: 60 m). Unit: m; range [10,
      # 10000].
      radius: 60.0
      # Width of each of the two lanes: 3.5 m, a rural road's lane; the road is 7 m
      # between its edges. Unit: m; range [2, 6].
      lane_width: 3.5
      # Arc length between the centreline polyline's points: 2 m chords of a 60 m arc
      # lie within 8 mm of it. Unit: m; range [0.1, 10].
      spacing: 2.0
      # Give every lane its corridor (the road's edges); false: lanes without edges, a
      # diagnostic (the metrics still judge against the road's edges). Unit: -; range
      # true/false.
      road_edges: true
      # The ego's corridor is its own lane (its left bound lane_width / 2 from its
      # centreline, the right one the road's edge): it never swerves into the oncoming
      # lane, so where it finds no safe strategy it stops in its own lane, not in the
      # other's way (seed 100, run 5, with the whole road: it swerved left, stopped
      # there and was hit). False: the whole road. The metrics judge against the
      # road's edges either way. Unit: -; range true/false.
      ego_keeps_lane: true
      # Length of both cars (issue 16: 5 m x 2 m cars). Unit: m; range [1, 20].
      car_length: 5.0
      # Width of both cars. Unit: m; range [0.5, 5].
      car_width: 2.0
      # Both cars brake to a standstill and do not back up (pcpg_sim
      # SimAgent.standstill: the speed along the lane's direction floored at 0);
      # false: eq. 33, a car brakes through zero and reverses. Unit: -; range
      # true/false.
      standstill: true
