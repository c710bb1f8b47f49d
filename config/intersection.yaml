# Intersection-crossing scenario (paper section VI-B) -- a ROS 2 parameter file.
# Read by pcpg study/sim/run and by the nodes (--ros-args --params-file
# config/intersection.yaml) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios.intersection); a bad value is refused with its key and allowed
# range. The reason for every value the paper leaves open is written beside it: the
# planner values this scenario sets carry its own reason.
# Regenerate with: .venv/bin/python tools/render_config.py intersection > config/intersection.yaml
/**:
  ros__parameters:
    planner:
      # Sampling time of eq. 33; the paper uses 0.5 s. Unit: s; range [0.01, 2].
      dt: 0.5
      # Intersection: 3 s (6 steps), not the oncoming 2 s. The corrector's safety
      # constraints look only as far as the horizon, so it must cover stopping plus
      # the time a crossing car occupies the conflict zone: 5 m/s / 3 m/s^2 = 1.7 s to
      # stop and 2 d_safe / v = 0.5-1.6 s for a crossing car at 5-15 m/s to pass:
      # 2.2-3.3 s, so 3 s. With 2 s the ego can enter the strip between two crossing
      # lanes before the second car is within the horizon and then find no safe
      # strategy (measured: seed 1, run 23, four ticks without one and a collision at
      # 3.42 m). The paper does not state its intersection horizon. Unit: -; range [1,
      # 20].
      horizon_steps: 6
      # Box bound on every action component: paper's [-3, 3]. Each component is
      # clipped on its own, so the norm of a planar command reaches sqrt(2) *
      # accel_max (4.24 m/s^2). Unit: m/s^2; range [0.1, 10].
      accel_max: 3.0
      # Intersection: 50 m, not the oncoming 15 m. J_ij = (d_d / d)^2 per step weighs
      # a car at distance d like a speed error of d_d / d m/s: at 15 m a pass at 4 m
      # costs what 3.7 m/s of lost speed does, and with known costs the game chose
      # passes at 1.6-3.5 m; at 50 m it costs 12.5 m/s. Chosen on calibration seeds
      # 101-103 only (40 runs each; never reported): pg-known 0/120 collisions
      # (closest 4.42 m; at 15 m 18/40 and at 35 m 4/40 on seed 101), pcpg 0/120,
      # pcpg-nominal 1/120, while pg with the assumed costs still collides (15/120).
      # Eq. 26 (the ego's cost minimiser safe whenever a safe strategy exists) then
      # fails on 11 of 105 sampled conflicts, against 40 at 15 m
      # (tests/core/test_eq26_safety_conscious.py). Unit: m; range [0.1, 100].
      comfort_distance: 50.0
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
      # Distance the centre keeps from a road edge (the corridor is each bound minus
      # this): half a 2 m wide car. Unit: m; range [0, 10].
      edge_margin: 1.0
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
      # Circles per car in the footprint cover (core/footprint.py): 1 is the paper's
      # point model (J_ij of the centres, the corrector keeps the centre distance
      # safe_distance); n > 1 covers each car's length x width rectangle with n equal
      # circles along its body axis, J_ij is the mean over the circle pairs and the
      # corrector keeps every circle pair r_i + r_j + footprint_margin apart. 3 covers
      # a 5 m x 2 m car with circles of radius 1.30 m. Unit: -; range [1, 9].
      footprint_circles: 1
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
      # A planar car brakes to a standstill and does not back up: in the corrector's
      # rollout of the ego and of every planar other, the speed along the car's lane
      # direction at each step is floored at 0, as a path car's is (the lateral speed
      # is kept; core/standstill.py). False: eq. 33 as the paper has it, a planar car
      # brakes through zero and reverses. Set it where the world's cars do not reverse
      # (pcpg_sim SimAgent.standstill). Unit: -; range true/false.
      standstill: false
      # What the corrector does when no strategy keeps the Theorem 3 constraints and
      # the ego's lane has road edges: true, it stops in its lane (of the grid actions
      # that keep it inside its corridor, the one slowest at the horizon's end, or
      # with stop_aside the one with the most room; core/standstill.py); false, the
      # paper's minimum-loss strategy, which weighs leaving the road like coming too
      # close and may leave it. Unit: -; range true/false.
      stop_in_lane: false
      # With stop_in_lane: of the corridor's grid actions the fallback takes the one
      # with the most room from the others on their observed lines (their zero-action
      # rollout), its rectangle on the road, ties by the least speed at the horizon's
      # end, and every answer of the corrector keeps the ego's rectangle on the road
      # (core/standstill.py). For a corridor that is the road (Table I's oncoming road
      # with edges, docs/results.md); false: the slowest action, which stops the ego
      # on its own line. Unit: -; range true/false.
      stop_aside: false
    scenario:
      # Run length: 12 s carries the ego from 30 m before to 30 m past the centre at 5
      # m/s, through both conflict points and out of the box. Unit: s; range [0.5,
      # 600].
      duration: 12.0
      # Lane centre to road centreline. 2.5 m (5 m lanes of a wide urban crossing)
      # puts opposing lanes 5 m apart, so oncoming vehicles pass outside d_safe = 4 m;
      # a 3.5 m lane would make every oncoming pass an overlap of the 2 m circles.
      # Unit: m; range [0, 10].
      lane_offset: 2.5
      # Initial speed of every vehicle: the 5 m/s the ego assumes as everyone's
      # desired speed, so the hidden desired speeds show up only as the others
      # accelerate, as in the paper's Fig. 8 story. Unit: m/s; range [0, 40].
      initial_speed: 5.0
      # Ego start before the centre. 30 m is 5.5 s to the first conflict point at 5
      # m/s: about 3 s longer than its 1.7 s / 4.2 m stop at 3 m/s^2, so a timely
      # decision can always yield, and long enough for the others to speed up. Unit:
      # m; range [5, 500].
      ego_distance: 30.0
      # v2 (eastbound, the ego's near-side crossing) start before the centre:
      # ego_distance - 2 lane_offset, so at 5 m/s both reach their conflict point
      # (lane_offset, -lane_offset) at the same instant -- a real conflict that any
      # desired speed above 5 m/s brings forward. Unit: m; range [5, 500].
      v2_distance: 25.0
      # v3 (westbound, far side) start: ego_distance + 2 lane_offset, the same
      # simultaneous arrival at (lane_offset, lane_offset). Unit: m; range [5, 500].
      v3_distance: 35.0
      # v4 (southbound, oncoming) start: it crosses v2, v3 and v5 at the same time as
      # the ego does, so it takes part in every crossing negotiation. Unit: m; range
      # [5, 500].
      v4_distance: 30.0
      # v5 (eastbound behind v2) start: 12 m behind v2, a 2.4 s gap at 5 m/s -- wide
      # enough to slot into only if both keep 5 m/s, closed by a fast v5. Unit: m;
      # range [5, 500].
      v5_distance: 37.0
      # Lower end of theta_j ~ U[1, 100]. Unit: -; range [0.001, 1000].
      theta_min: 1.0
      # Upper end of theta_j (paper): 100 weighs collision avoidance very lightly, a
      # safety-agnostic driver. Unit: -; range [0.001, 1000].
      theta_max: 100.0
      # Lower end of the desired speed v_j ~ U[5, 15] (paper). Unit: m/s; range [0,
      # 60].
      speed_min: 5.0
      # Upper end of v_j (paper); the ego assumes 5 m/s for all. Unit: m/s; range [0,
      # 60].
      speed_max: 15.0
      # How fast a simulated driver may change its action (K1's six-sigma jerk), as in
      # the oncoming scenario. Unit: m/s^3; range [0, 1000].
      jerk_limit: 2.94
      # Std of the Gaussian noise on every position the ego observes of the other
      # vehicles (each axis, each tick; 0 = exact, the paper's setting). The ego's own
      # state stays exact: noise models the perception of others. Unit: m; range [0,
      # 10].
      obs_noise_pos: 0.0
      # Std of the Gaussian noise on every velocity the ego observes of the others
      # (each axis, each tick; 0 = exact). Unit: m/s; range [0, 10].
      obs_noise_vel: 0.0
      # Give every lane its road's edges (two-lane roads 4 lane_offset wide, issue
      # 16); false: the paper's lanes without edges. Unit: -; range true/false.
      road_edges: false
      # Length of every car (the sim's default car). Unit: m; range [1, 20].
      car_length: 4.4
      # Width of every car. Unit: m; range [0.5, 5].
      car_width: 1.8
