# Merging with naturalistic traffic: NGSIM US-101 on-ramp merges (paper section VI-C,
# Table II) -- a ROS 2 parameter file.
# Read by pcpg study merge (alias pcpg merge-study) and pcpg replay bags/ngsim/EPISODE
# --closed-loop and by the nodes (--ros-args --params-file config/merge.yaml) through one
# typed schema (pcpg_planner.core.config, pcpg_sim.core.scenarios.merge); a bad value is
# refused with its key and allowed range. The reason for every value the paper leaves open
# is written beside it: the planner values this scenario sets carry its own reason.
# The planner values below are in a scaled lane frame: the simulator plans in a straight
# frame along the lane, (s / kappa, d) with kappa = scenario.longitudinal_scale = 2.5 (s
# the distance along the lane, d across it): positions and speeds along the lane are
# divided by kappa before the planner sees them, and its commands along the lane
# multiplied by kappa. Along the lane every planner length, speed and acceleration is
# kappa times larger on the road: the circles of safe_distance 3 m are ellipses 7.5 m long
# and 3 m wide, comfort_distance 8 m is 20 m along the lane, accel_max 1.4 m/s^2 is 3.5
# m/s^2 along it, and r_lon 6.25 (per scaled (m/s)^2) is 1 per real (m/s)^2. Across the
# lane the values are as written. PlannerConfig.from_yaml(this file) in a world-frame
# planner (the library API) takes them as written in every direction: it gets circles, not
# ellipses; rescale them or start from config/oncoming.yaml (README, "Use as a library").
# Regenerate with: .venv/bin/python tools/render_config.py merge > config/merge.yaml
/**:
  ros__parameters:
    planner:
      # Sampling time of eq. 33; the paper uses 0.5 s. Unit: s; range [0.01, 2].
      dt: 0.5
      # 1.5 s at dt 0.5 s: the Theorem 2 reachable-set radius grows as dt^3 C k^3 and
      # reaches 3.4 m at the 4th step with C = 2.94, which next to a car in the next
      # lane leaves no safe strategy at all; at 3 steps it is 1.5 m, and the 0.1 s
      # replanning sees further anyway. Unit: -; range [1, 20].
      horizon_steps: 3
      # In the lane frame of merge.yaml's scenario.longitudinal_scale (kappa = 2.5):
      # lateral acceleration within 1.4 m/s^2 (a brisk but ordinary lane change) and
      # longitudinal within kappa * 1.4 = 3.5 m/s^2. Unit: m/s^2; range [0.1, 10].
      accel_max: 1.4
      # d_d of eq. 36 in the lane frame: 8 m across and 20 m along the lane (kappa =
      # 2.5), i.e. 1.3 s at 15 m/s, where a driver starts to feel the car ahead or
      # behind. Unit: m; range [0.1, 100].
      comfort_distance: 8.0
      # delta of eq. 36; keeps J_ij finite at contact, caps it at d_d^2/delta per
      # step. Unit: m^2; range [1e-06, 100].
      delta: 1.0
      # Pull to the lateral reference (the side lane's centre while the ego waits,
      # lane 5's once it commits, scenario.merge_policy): 3.7 m off costs ~14 per
      # step, several times the pair cost of a car 10 m ahead, so a committed ego
      # crosses the lane line within the 3 s of scenario.lane_change_time. Unit:
      # 1/m^2; range [0, 1000].
      q_lat: 1.0
      # Q on longitudinal position: 0, no agent wants a fixed spot. Unit: 1/m^2; range
      # [0, 1000].
      q_lon: 0.0
      # R on the speed error in the lane frame: the frame divides speeds along the
      # lane by kappa = 2.5, so 6.25 = kappa^2 is the oncoming value 1 s^2/m^2 in real
      # units. Unit: s^2/m^2; range [1e-06, 1000].
      r_lon: 6.25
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
      # Not used in a merge episode (scenario.desired_speed_mode sets it every tick);
      # 15 m/s is the typical speed of these windows. Unit: m/s; range [0, 60].
      ego_desired_speed: 15.0
      # theta the ego assumes for every other agent (paper: 1). Unit: -; range [0.001,
      # 1000].
      assumed_theta: 1.0
      # Naturalistic traffic: each other vehicle is assumed to hold the speed it is
      # observed at. Unit: -; range one of fixed, current.
      assumed_speed_mode: "current"
      # Desired speed the ego assumes for others in 'fixed' mode (paper: 5 m/s). Unit:
      # m/s; range [0, 60].
      assumed_desired_speed: 5.0
      # d_safe in the lane frame: an ellipse 3 m across (lane centres are 3.7 m apart,
      # a car is 1.8 m wide) and kappa * 3 = 7.5 m along the lane (a 4.4 m car plus 3
      # m), before the reachable-set radii. Unit: m; range [0, 50].
      safe_distance: 3.0
      # K1 of Theorem 2: the paper's 99.9% highway jerk bound (1.47 m/s^3); its six-
      # sigma 2.94 makes the reachable sets wider than the 3.7 m lane spacing within
      # the horizon. Unit: m/s^3; range [0, 100].
      k1: 1.47
      # K2 = K1, as the paper suggests; enforced on the predictor. Unit: m/s^3; range
      # [0, 100].
      k2: 1.47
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
      # dT of the TTC rule |T_j1 - T_1j| <= dT: 3 s is about twice the 1.5 s time
      # headway of dense freeway traffic, so the leader and follower of the gap the
      # ego aims for are players and vehicles well ahead or behind are not. Unit: s;
      # range [0, 60].
      delta_t: 3.0
      # Cap on the surrounding players: the paper's merge study used 3, highway games
      # up to 6; 4 covers the lane-5 leader and follower plus the lane-6 leader and
      # one more. Unit: -; range [0, 10].
      max_players: 4
      # Field of view for player selection: 80 m is over 5 s at the 15 m/s speeds of
      # these windows. Unit: m; range [1, 1000].
      max_range: 80.0
      # Lateral offset under which parallel paths share a lane: 2/3 of the 3.7 m lane
      # width, so a car in the next lane is not 'in the lane' but one half-way through
      # a lane change is. Unit: m; range [0.1, 10].
      lateral_threshold: 2.5
      # The vehicles ahead of the ego within this distance, in lane 5 and in the
      # ramp/auxiliary lane, set its desired speed (the traffic it follows and merges
      # into): 50 m is about 3 s ahead at 15 m/s. Unit: m; range [1, 1000].
      speed_window: 50.0
      # kappa of the lane-aligned planning frame (s / kappa, d): the planner's circles
      # of radius r become ellipses kappa*r long and r wide on the road, so d_safe = 3
      # m keeps 7.5 m between centres along the lane (a 4.4 m car plus 3 m) but only 3
      # m across (lane centres are 3.7 m apart). The double integrator is linear, so
      # the scaled frame is exact; the action box accel_max then bounds lateral
      # acceleration by accel_max and longitudinal by kappa * accel_max. Unit: -;
      # range [1, 10].
      longitudinal_scale: 2.5
      # The ego's desired speed: 'traffic' = mean speed of the vehicles ahead (see
      # speed_window), re-read each tick; 'initial' = the merger's own recorded speed
      # at step 0 (the speed it chose to drive); 'max' = the larger of the two: a
      # driver keeps its own pace unless the traffic it joins is faster (with
      # 'traffic' alone the ego fell 14-16% below the humans who drove faster than
      # lane 5, e.g. 19_1 v452). Unit: -; range one of traffic, initial, max.
      desired_speed_mode: "max"
      # A human merge is safety-critical when its minimum longitudinal distance is
      # below this: 15 m is a 1 s headway at 15 m/s (the paper used 40 m on I-80).
      # Unit: m; range [0, 1000].
      critical_gap: 15.0
      # An episode has a real merge window when the human needed at least this long
      # from the episode start to enter lane 5: a lane change takes 1.5-4 s, so a
      # merger already crossing at the start leaves nothing to plan. Unit: s; range
      # [0, 60].
      min_window: 1.5
      # Table II's safety comparison (observation 2): PCPG's minimum longitudinal
      # distance (over the steps after its first command) within this of the human's
      # is a tie and counts as not worse. 0.05 m (the decided criterion, DESIGN.md
      # section 7) is about 1% of a car length, a difference no driver perceives, so
      # it is counted neither way. Unit: m; range [0, 10].
      distance_tie: 0.05
      # When the ego's lateral reference moves to lane 5: 'gap' = it keeps the centre
      # of its own lane (auxiliary lane or on-ramp) until the lane-5 gap beside it
      # passes the acceptance rule (accept_lead_headway, accept_lag_headway) or the
      # deadline is near (lane_change_time), as a driver on a US-101 auxiliary lane
      # may wait; 'immediate' = lane 5 from the first tick, for comparison: it merges
      # early into the nearest gap and keeps less room than the humans
      # (docs/results.md, merge section). Unit: -; range one of gap, immediate.
      merge_policy: "gap"
      # Gap acceptance, ahead: the bumper-to-bumper gap to the lane-5 vehicle ahead
      # must be at least this time at the ego's speed. 1 s is the safety-critical line
      # of critical_gap (15 m at 15 m/s) and the lower end of the 1-2 s time headways
      # of dense freeway traffic, so an accepted merge starts outside the critical
      # range. Unit: s; range [0, 10].
      accept_lead_headway: 1.0
      # Gap acceptance, behind: the gap to the lane-5 vehicle behind must be at least
      # this time at that vehicle's speed (its time headway once the ego is in), 1 s
      # for the same reason as accept_lead_headway. Unit: s; range [0, 10].
      accept_lag_headway: 1.0
      # Duration of the lane change, used twice: the acceptance rule must still hold
      # after it if everyone keeps their speed, and the ego commits to lane 5 (forced
      # merge) once less than this is left before the deadline (the end of the
      # recorded window or of the mapped lane 5). 3 s: to bring the centre from the
      # auxiliary-lane centre (3.7 m off) over the lane line takes ~2.7 s at the 1.4
      # m/s^2 lateral bound (bang-bang, 2 sqrt(2.5 m / 1.4 m/s^2)); observed freeway
      # lane changes last 3-6 s. Unit: s; range [0.1, 20].
      lane_change_time: 3.0
      # Agent id of the PCPG ego in the game. Unit: -; range [-inf, inf].
      ego_id: "ego"
