# Intersection with curved turning paths: unprotected left turn on a 12 m arc, an oncoming
# right turn on a 10 m arc, 5 m x 2 m cars (issue 16) -- a ROS 2 parameter file.
# Read by pcpg study/sim/run and by the nodes (--ros-args --params-file
# config/intersection_turns.yaml) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios.intersection_turns); a bad value is refused with its key and
# allowed range. The reason for every value the paper leaves open is written beside it:
# the planner values this scenario sets carry its own reason.
# Regenerate with: .venv/bin/python tools/render_config.py intersection_turns > config/intersection_turns.yaml
/**:
  ros__parameters:
    planner:
      # Sampling time of eq. 33; the paper uses 0.5 s. Unit: s; range [0.01, 2].
      dt: 0.5
      # 3 s (6 steps), as at the straight intersection: stopping from 5 m/s at 3 m/s^2
      # (1.7 s) plus the time a crossing car takes to pass the conflict zone. Unit: -;
      # range [1, 20].
      horizon_steps: 6
      # Box bound on every action component: paper's [-3, 3]. Each component is
      # clipped on its own, so the norm of a planar command reaches sqrt(2) *
      # accel_max (4.24 m/s^2). Unit: m/s^2; range [0.1, 10].
      accel_max: 3.0
      # 50 m, as at the straight intersection (issue 17's calibration on seeds
      # 101-103): at 15 m the game trades a close pass for speed. Unit: m; range [0.1,
      # 100].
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
      # the cover on: three circles of radius 1.30 m cover each 5 m x 2 m car, so the
      # game and the corrector see the cars' length and heading (issue 16). Unit: -;
      # range [1, 9].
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
      # Run length: 12 s carries the ego at 5 m/s from its start through the 19 m
      # quarter arc (6.7 s in) and 26 m into its exit lane. Unit: s; range [0.5, 600].
      duration: 12.0
      # Lane width: 3.5 m, an urban lane; each road has one lane each way (7 m), lane
      # centres 1.75 m right of the road's centreline (traffic keeps right). Unit: m;
      # range [2.5, 6].
      lane_width: 3.5
      # Radius of the ego's left turn (its lane centre): 12 m, a left turn at an urban
      # crossing; at 5 m/s it needs 2.1 m/s^2 of lateral acceleration. It starts 10.25
      # m before the crossing road's centreline and ends on the exit lane's centre:
      # the path stays on the roads and the box (tested). Unit: m; range [5, 50].
      left_radius: 12.0
      # Radius of v3's right turn: 10 m, half a lane inside a kerb of radius 8.25 m
      # (right_radius - lane_width / 2, the corner fillets' radius); 3.6 m/s^2 lateral
      # at its top desired speed of 6 m/s. Unit: m; range [4, 50].
      right_radius: 10.0
      # Point spacing of the straight parts of the polylines (the arcs have a point
      # every 5 deg: within 11 mm of a 12 m arc). Unit: m; range [0.1, 10].
      spacing: 1.0
      # Straight exit of each polyline past its arc (beyond it the lane continues
      # straight anyway): longer than a run's travel at 15 m/s after the turn. Unit:
      # m; range [5, 1000].
      exit_length: 80.0
      # Initial speed of every car: the 5 m/s the ego assumes as everyone's desired
      # speed, as at the straight intersection. Unit: m/s; range [0, 40].
      initial_speed: 5.0
      # Ego start before the crossing road's centreline: 14.75 m of approach before
      # its arc; at 5 m/s its rectangle enters v4's and v2's lanes at about 3.9 s
      # (tools/turns_conflicts.py), more than the 1.7 s / 4.2 m it needs to stop at 3
      # m/s^2. Unit: m; range [11, 500].
      ego_distance: 25.0
      # v2 (oncoming, straight) start: at 5 m/s it occupies the ego's swept path over
      # 3.8-5.8 s, when the ego is in v2's lane (3.8-5.7 s): a simultaneous arrival,
      # as at the straight intersection; any desired speed above 5 m/s brings it
      # forward, below 5 back. Unit: m; range [5, 500].
      v2_distance: 22.0
      # v3 (oncoming, turning right into the ego's exit lane) start: 9 m behind v2 (4
      # m between the bumpers at the start; v3 is the slower), so at 5 m/s it enters
      # the exit lane the ego turns into at the same instant (5.45 s). Unit: m; range
      # [12, 500].
      v3_distance: 31.0
      # v4 (from the ego's left, straight) start: at 5 m/s it occupies the ego's swept
      # path over 3.9-5.9 s while the ego is in v4's lane (3.95-5.85 s), the same
      # simultaneous arrival. Unit: m; range [5, 500].
      v4_distance: 26.5
      # Lower end of theta_j ~ U[1, 100]. Unit: -; range [0.001, 1000].
      theta_min: 1.0
      # Upper end of theta_j (paper's intersection): 100 weighs collision avoidance
      # very lightly. Unit: -; range [0.001, 1000].
      theta_max: 100.0
      # Lower end of a straight driver's desired speed ~ U[5, 15] (the paper's
      # intersection). Unit: m/s; range [0, 60].
      speed_min: 5.0
      # Upper end of a straight driver's desired speed. Unit: m/s; range [0, 60].
      speed_max: 15.0
      # Lower end of the right-turner's desired speed ~ U[3, 6]: a driver turning on a
      # 10 m arc keeps its lateral acceleration under 3.6 m/s^2. Unit: m/s; range [0,
      # 60].
      turn_speed_min: 3.0
      # Upper end of the right-turner's desired speed. Unit: m/s; range [0, 60].
      turn_speed_max: 6.0
      # How fast a simulated driver may change its action (K1's six-sigma jerk). Unit:
      # m/s^3; range [0, 1000].
      jerk_limit: 2.94
      # Give every lane its road's edges as its corridor: half a lane to its right
      # (the kerb), one and a half to its left (the road's far edge); false: lanes
      # without edges, a diagnostic (calibration seed 100, runs 0-5, pcpg: the same
      # outcomes, progress within 0.4 m). Unit: -; range true/false.
      road_edges: true
      # Length of every car (issue 16: 5 m x 2 m cars). Unit: m; range [1, 20].
      car_length: 5.0
      # Width of every car. Unit: m; range [0.5, 5].
      car_width: 2.0
      # Std of the Gaussian noise on every position the ego observes of the other
      # vehicles (each axis, each tick; 0 = exact, the paper's setting). The ego's own
      # state stays exact: noise models the perception of others. Unit: m; range [0,
      # 10].
      obs_noise_pos: 0.0
      # Std of the Gaussian noise on every velocity the ego observes of the others
      # (each axis, each tick; 0 = exact). Unit: m/s; range [0, 10].
      obs_noise_vel: 0.0
