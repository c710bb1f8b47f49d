# Straight four-lane highway, 5 m x 2 m cars, road edges, 6-12 IDM drivers, ego lane
# changes (issue 16) -- a ROS 2 parameter file.
# Read by pcpg study/sim/run and by the nodes (--ros-args --params-file
# config/highway4.yaml) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios.highway4); a bad value is refused with its key and allowed
# range. The reason for every value the paper leaves open is written beside it: the
# planner values this scenario sets carry its own reason.
# Regenerate with: .venv/bin/python tools/render_config.py highway4 > config/highway4.yaml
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
      # d_d: 6 m, 1.6 lane widths: a car side by side in the next lane (3.7 m) costs
      # 36 / 14.7 = 2.4 per step, not the 15 m default's 15, which pushed the ego 1.7
      # m off its lane centre and then 4 m into the lane beside, 4.5 m behind a car
      # (seed 100, runs 0-19, method pcpg: 10th-percentile front gap 6.1 m -> 31.6 m
      # at the worst run; the IDM speed rule keeps the following gap) Unit: m; range
      # [0.1, 100].
      comfort_distance: 6.0
      # delta of eq. 36; keeps J_ij finite at contact, caps it at d_d^2/delta per
      # step. Unit: m^2; range [1e-06, 100].
      delta: 1.0
      # Q on the lateral offset from the lane reference: 1 (not 0.1), so a car exactly
      # alongside (its push 2 d_d^2 d / (d^2 + delta)^2 = 1.2 per m per step at 3.7 m,
      # less farther out) is balanced by 2 q_lat dy within about 0.45 m of the centre,
      # and a 3.7 m lane change pulls at the box limit (seed 100, runs 0-19, method
      # pcpg: mean offset from the nearest lane centre 0.11 m, heading deviation at
      # most 4.2 deg) Unit: 1/m^2; range [0, 1000].
      q_lat: 1.0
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
      # scenario.ego_speed; the lane-change policy sets it every tick (its IDM speed
      # behind its lane's leader) Unit: m/s; range [0, 60].
      ego_desired_speed: 30.0
      # theta the ego assumes for every other agent (paper: 1). Unit: -; range [0.001,
      # 1000].
      assumed_theta: 1.0
      # each other is assumed to want the speed it is observed at (the ego cannot know
      # the sampled desired speeds); theta typical (1) Unit: -; range one of fixed,
      # current.
      assumed_speed_mode: "current"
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
      # the others are jerk-limited IDM drivers on their lanes (K1 =
      # scenario.jerk_limit, inside the action box): eq. 19 alone bounds them, and the
      # ball of C = K1 + K2 left no safe strategy between road edges on the oncoming
      # arc (docs/results.md) Unit: -; range one of ball, jerk.
      reach_set: "jerk"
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
      # Run length: 15 s, 450 m at 30 m/s, time for one or two lane changes past
      # slower traffic (a pcpg run is about 30 ticks of a 5-player game: 200 runs x 3
      # methods fit in an hour on two loaded cores). Unit: s; range [0.5, 600].
      duration: 15.0
      # Lanes of the road (issue 16: four). Unit: -; range [2, 8].
      lanes: 4
      # Lane width, centre to centre: 3.7 m, a US freeway's; the road is 14.8 m
      # between its edges. Unit: m; range [2.5, 6].
      lane_width: 3.7
      # Length of every car (issue 16: 5 m x 2 m cars). Unit: m; range [1, 20].
      car_length: 5.0
      # Width of every car. Unit: m; range [0.5, 5].
      car_width: 2.0
      # The ego's starting lane (0 the rightmost): the second, with lanes to change to
      # on both sides. Unit: -; range [0, 7].
      ego_lane: 1
      # The ego's initial and desired speed: 30 m/s (108 km/h), inside the others'
      # range, so it meets both slower cars to pass and faster ones to let by. Unit:
      # m/s; range [0, 60].
      ego_speed: 30.0
      # Fewest other vehicles (issue 16: 6-12). Unit: -; range [1, 30].
      min_vehicles: 6
      # Most other vehicles. Unit: -; range [1, 30].
      max_vehicles: 12
      # The start grid's spacing along each lane: 40 m, so two cars of one lane start
      # at least 40 - 2 slot_jitter - 5 = 19 m bumper to bumper (0.6 s at 30 m/s):
      # dense but not touching. Unit: m; range [10, 500].
      slot_spacing: 40.0
      # Grid slots behind the ego's start (to -80 m): cars that come up from behind.
      # Unit: -; range [0, 20].
      slots_behind: 2
      # Grid slots ahead of the ego's start (to +160 m, 5 s at 30 m/s): the 4 x 7 - 1
      # = 27 slots hold up to 12 cars. Unit: -; range [0, 20].
      slots_ahead: 4
      # Each start ~ U[-8, 8] m about its slot. Unit: m; range [0, 100].
      slot_jitter: 8.0
      # An other's desired speed ~ U[25, 33] m/s (90-119 km/h, the issue's highway
      # speeds). Unit: m/s; range [0, 60].
      speed_min: 25.0
      # Upper end of the others' desired speeds. Unit: m/s; range [0, 60].
      speed_max: 33.0
      # An other's aggressiveness theta ~ U[1, 10] (the oncoming range): theta 1 keeps
      # headway_max. Unit: -; range [0.001, 1000].
      theta_min: 1.0
      # Upper end of theta: 10 keeps headway_min. Unit: -; range [0.001, 1000].
      theta_max: 10.0
      # IDM time gap of the most aggressive driver: 0.8 s, a tailgater (the observed
      # short end of freeway headways). Unit: s; range [0.1, 10].
      headway_min: 0.8
      # IDM time gap of the most cautious driver: 1.8 s, the two-second rule. Unit: s;
      # range [0.1, 10].
      headway_max: 1.8
      # IDM's largest acceleration a of every driver, the ego's speed rule's too: 1.5
      # m/s^2, a car's gentle pick-up. Unit: m/s^2; range [0.1, 10].
      idm_accel: 1.5
      # IDM's comfortable deceleration b: 2 m/s^2. Unit: m/s^2; range [0.1, 10].
      idm_decel: 2.0
      # IDM's standstill gap s0: 2 m. Unit: m; range [0, 50].
      idm_min_gap: 2.0
      # How fast an other's acceleration may change: K1 (2.94), so Theorem 2's premise
      # holds by construction; its acceleration stays in the action box. Unit: m/s^3;
      # range [0, 1000].
      jerk_limit: 2.94
      # A car occupies a lane (its follower sees it, a gap rule counts it) when its
      # centre is within this of the lane's centre: 3.7 / 2 + 2 / 2 - 0.3, a car 0.3 m
      # into the lane with its side; a car changing lanes occupies both. Unit: m;
      # range [0, 10].
      occupy: 2.55
      # The time gap of the ego's speed rule (its IDM behind its lane's leader): 1.5
      # s, a careful driver's. Unit: s; range [0.1, 10].
      ego_headway: 1.5
      # The ego's desired speed is its speed plus its IDM acceleration times this
      # (clipped to [0, ego_speed]): 1 s, two ticks, so the game's speed cost follows
      # the rule without lagging it (seed 100, runs 0-19, method pcpg). Unit: s; range
      # [0.1, 10].
      speed_lookahead: 1.0
      # MOBIL's threshold: change lanes when the ego's IDM acceleration in the
      # adjacent lane beats the present one's by this (politeness 0). Unit: m/s^2;
      # range [0, 10].
      change_gain: 0.3
      # Gap acceptance of a change: at least this time ahead (at the ego's speed) and
      # behind (at the follower's) plus change_min_gap, now and after change_time at
      # the present speeds. Unit: s; range [0, 10].
      change_headway: 1.0
      # Gap acceptance: bumper room on top of the headway (one car length). Unit: m;
      # range [0, 100].
      change_min_gap: 5.0
      # How long a lane change takes (the gap must hold after it): 3 s, as the highway
      # merge's. Unit: s; range [0.1, 20].
      change_time: 3.0
      # A change is abandoned (back to the lane it left) while the ego's centre has
      # not crossed the lane line when the gap no longer passes the acceptance rule
      # with this headway and no horizon: half the acceptance's, so an accepted gap is
      # not abandoned at once. Unit: s; range [0, 10].
      abort_headway: 0.5
      # Time after a change is completed or abandoned before the next: no weaving.
      # Unit: s; range [0, 60].
      change_cooldown: 4.0
      # A change is completed when the ego's centre is this close to the new lane's
      # centre. Unit: m; range [0.01, 5].
      settle: 0.5
      # Cap on the ego's players: the nearest to it (the planner nodes' max_players);
      # 4 (a 5-player game) keeps a tick to tens of ms. Unit: -; range [0, 30].
      max_players: 4
      # Give the ego's lane the road's edges as its corridor; false: a diagnostic
      # without them. Unit: -; range true/false.
      road_edges: true
