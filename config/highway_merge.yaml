# Highway merge: an on-ramp ego merges into a main lane of deciding drivers before its
# lane ends (paper section VI's third scenario) -- a ROS 2 parameter file.
# Read by pcpg study/sim/run and by the nodes (--ros-args --params-file
# config/highway_merge.yaml) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios.highway_merge); a bad value is refused with its key and allowed
# range. The reason for every value the paper leaves open is written beside it: the
# planner values this scenario sets carry its own reason.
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
# Regenerate with: .venv/bin/python tools/render_config.py highway_merge > config/highway_merge.yaml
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
      # Pull to the lateral reference, for the ego and every driver's typical cost:
      # the road has no edge in the game, and with merge.yaml's 1 a merged ego pressed
      # by a closing follower escaped sideways past the lane end in 5 of seed 100's
      # first 20 runs (2 with 4): 2 m off costs 16 per step, above the pair cost of a
      # car one d_d away (seed 100, runs 0-49, method pcpg). Unit: 1/m^2; range [0,
      # 1000].
      q_lat: 4.0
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
      # The ego's desired speed in the planning frame: scenario.ego_speed 15 m/s /
      # kappa 2.5 = 6 (the frame divides speeds along the lane by kappa); while it
      # lines up with a gap the scenario sets it every tick. Unit: m/s; range [0, 60].
      ego_desired_speed: 6.0
      # theta the ego assumes for every other agent (paper: 1). Unit: -; range [0.001,
      # 1000].
      assumed_theta: 1.0
      # Each main-lane vehicle is assumed to want the speed it is observed at (the ego
      # cannot know the sampled desired speeds); its theta is assumed typical (1).
      # Unit: -; range one of fixed, current.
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
      # Run length: long enough for an ego that found no gap to stop at the stop line,
      # let the platoon pass and merge behind it; on seed 100's run 35 that merge came
      # at 21.0 s (16 s ended 2 of the 50 runs before it) (seed 100, runs 0-49, method
      # pcpg). Unit: s; range [0.5, 600].
      duration: 22.0
      # Lane width, centre to centre: 3.7 m, as the NGSIM US-101 lanes (and US freeway
      # lanes) the merge set-up was built for. Unit: m; range [2.5, 6].
      lane_width: 3.7
      # Where the merge lane ends, from the ego's start: 200 m, 13 s at 15 m/s -- a
      # short acceleration lane of a freeway on-ramp, room for two or three gaps of
      # dense traffic to pass. With 150 m, 1 of seed 100's 50 runs did not merge: the
      # ego slowed to let a closing pair pass and ran out of lane (seed 100, runs
      # 0-49, method pcpg). Unit: m; range [20, 2000].
      lane_end: 200.0
      # The ego's initial and desired speed: the middle of the main lane's speeds, an
      # on-ramp driver already at traffic speed. Unit: m/s; range [0, 40].
      ego_speed: 15.0
      # Fewest main-lane vehicles (3-6). Unit: -; range [1, 10].
      min_vehicles: 3
      # Most main-lane vehicles. Unit: -; range [1, 10].
      max_vehicles: 6
      # The first main-lane vehicle's start relative to the ego, along the road, ~
      # U[lead_min, lead_max]: from 10 m behind to 40 m ahead, so the platoon behind
      # it comes past the merging ego. Unit: m; range [-200, 200].
      lead_min: -10.0
      # Upper end of the first vehicle's start. Unit: m; range [-200, 200].
      lead_max: 40.0
      # Bumper-to-bumper gap between consecutive main-lane vehicles ~ U[gap_min,
      # gap_max]: 8-40 m is 0.5-2.7 s at 15 m/s, dense to free freeway traffic, so
      # some gaps are too short to take and others take the ego with room. Unit: m;
      # range [0, 200].
      gap_min: 8.0
      # Upper end of the gaps. Unit: m; range [0, 400].
      gap_max: 40.0
      # A main-lane vehicle's initial and desired speed ~ U[speed_min, speed_max]:
      # 12-18 m/s, the 43-65 km/h of dense freeway traffic (the US-101 windows). Unit:
      # m/s; range [0, 40].
      speed_min: 12.0
      # Upper end of the main-lane speeds. Unit: m/s; range [0, 40].
      speed_max: 18.0
      # Lower end of a main-lane driver's theta ~ U[1, 10]. Unit: -; range [0.001,
      # 1000].
      theta_min: 1.0
      # Upper end of theta: 10, the oncoming scenario's range: up to ten times less
      # weight on the pair cost than the typical driver the ego assumes (theta 1), a
      # driver who does not make room. Unit: -; range [0.001, 1000].
      theta_max: 10.0
      # How fast a main-lane driver may change its action, in the planning frame: K1
      # of highway_merge's planner (1.47), so Theorem 2's premise holds by
      # construction. Unit: m/s^3; range [0, 1000].
      jerk_limit: 1.47
      # kappa of the planning frame (s / kappa, d), as merge.yaml's: d_safe = 3 m is
      # then 7.5 m along the lane (a 4.4 m car plus 3 m) and 3 m across (lanes 3.7 m
      # apart, cars 1.8 m wide), and the action box bounds lateral acceleration by
      # accel_max and longitudinal by kappa accel_max. Unit: -; range [1, 10].
      longitudinal_scale: 2.5
      # A main-lane driver attends to the ego within this distance (and always to the
      # vehicles directly ahead and behind in its lane): 60 m is 4 s at 15 m/s, beyond
      # the 1.5 s horizon's reach at any closing speed here. Unit: m; range [1, 1000].
      attend_range: 60.0
      # dT of the ego's TTC player rule, as merge.yaml's (about twice a 1.5 s
      # headway). Unit: s; range [0, 60].
      delta_t: 3.0
      # Cap on the ego's players, as merge.yaml's: the leader and follower of the gap
      # beside it and one more each way. Unit: -; range [0, 10].
      max_players: 4
      # Gap acceptance ahead (gap_rule): at least this time at the ego's speed to the
      # main-lane vehicle ahead, now and after lane_change_time. 0.5 s (7.5 m at 15
      # m/s, over the 6.9 m the corrector needs, see line_up_gap): a gap lined up with
      # passes at its middle. merge.yaml's 1 s asks for 34 m gaps, which the 8-40 m
      # gaps here seldom offer, so every merge came at the deadline. Chosen here (seed
      # 100, runs 0-49, method pcpg), not on NGSIM. Unit: s; range [0, 10].
      accept_lead_headway: 0.5
      # Gap acceptance behind: at least this time at the follower's speed, 0.5 s for
      # the same reason; chosen here (seed 100, runs 0-49, method pcpg). Unit: s;
      # range [0, 10].
      accept_lag_headway: 0.5
      # The lane change's duration: the acceptance rule must still hold after it with
      # everyone at their present speeds. 3 s: ~2.7 s to move the 3.7 m at the 1.4
      # m/s^2 lateral bound, as merge.yaml's; kept here (seed 100, runs 0-49, method
      # pcpg). Unit: s; range [0.1, 20].
      lane_change_time: 3.0
      # Lining up: until it is in the main lane the ego aims at the middle of the
      # main-lane gap at least this long bumper to bumper (or the open road ahead of
      # the first vehicle or behind the last) whose middle it reaches first, at that
      # gap's speed. 24 m leaves 9.8 m each side of a 4.4 m ego: the 7.5 m centre
      # spacing of d_safe along the lane plus the ~3.7 m of the reachable sets at the
      # horizon's end (1.5 m in the planning frame, times kappa) is 6.9 m bumper to
      # bumper. With 20 m, 1 of seed 100's first 20 runs did not merge (seed 100, runs
      # 0-49, method pcpg). Unit: m; range [0, 500].
      line_up_gap: 24.0
      # Lining up: the target gap is kept (by its two vehicles) while it is at least
      # this long bumper to bumper, so a follower closing in a little does not send
      # the ego to another gap; below 18 m a gap no longer holds the ego with the 6.9
      # m each side the corrector needs (see line_up_gap). With 12 m, 3 of seed 100's
      # first 20 runs did not merge (seed 100, runs 0-49, method pcpg). Unit: m; range
      # [0, 500].
      line_up_keep: 18.0
      # Lining up: the ego's desired speed is the target gap's speed plus its distance
      # to the gap's middle over this time: 4 s closes a 20 m offset at 5 m/s, within
      # the 10 s of the merge lane and gentle enough for the 1.5 s horizon to follow
      # (seed 100, runs 0-49, method pcpg). Unit: s; range [0.1, 60].
      line_up_time: 4.0
      # Slowest desired speed while lining up: an on-ramp driver slows to let a
      # platoon pass but does not stop on a freeway acceleration lane. Unit: m/s;
      # range [0, 40].
      line_up_speed_min: 5.0
      # Fastest desired speed while lining up: 20 m/s, 2 m/s above the fastest main-
      # lane vehicle, to get ahead of a slow one. Unit: m/s; range [0, 60].
      line_up_speed_max: 20.0
      # The stop line's distance before the lane end: an ego that has not accepted a
      # gap slows to stop here and waits. 20 m leaves a stopped ego the room to move
      # its centre into the main lane (1.85 m across) while pulling away behind the
      # gap it accepts (seed 100, runs 0-49, method pcpg). Unit: m; range [0, 500].
      end_margin: 20.0
      # The deceleration the ego's speed cap before the stop line (and, once committed
      # but not yet in the main lane, before the lane end itself) is planned with: v
      # <= sqrt(2 b d). 2 m/s^2 is a driver's firm but comfortable braking, well
      # inside the action box, so the planner can follow the cap (seed 100, runs 0-49,
      # method pcpg). Unit: m/s^2; range [0.1, 10].
      stop_decel: 2.0
      # Abandoning a closing gap: a committed ego not yet in the main lane goes back
      # to the merge lane and takes a gap behind when the bumper gap to the main-lane
      # car ahead of or behind it would be under this within abort_horizon at the
      # present speeds. 4 m is under the 7.5 m the acceptance rule asks at 15 m/s, so
      # an accepted gap is not abandoned at once (seed 100, runs 0-49, method pcpg).
      # Unit: m; range [0, 100].
      abort_gap: 4.0
      # How far ahead the abandoning rule looks (see abort_gap): 1.5 s, the planner's
      # horizon (seed 100, runs 0-49, method pcpg). Unit: s; range [0, 20].
      abort_horizon: 1.5
      # Give a merged ego's planner the main lane's road edges (MergingEgo.main_lane:
      # a barrier in its cost and a hard bound on its corrected action). Off: on seed
      # 100's 50 runs the edges left the corrector without a safe strategy on 58-68
      # ticks (2 without them) and 1 run collided, and still 2-5 runs crossed the lane
      # end (seed 100, runs 0-49, method pcpg). Unit: -; range true/false.
      road_edges: false
      # Road edge of a merged ego (MergingEgo.main_lane): the corridor's right edge
      # narrows from the merge lane's outer edge to the main lane's over this length
      # before the lane end, so the planner's 1.5 s horizon (22 m at 15 m/s) sees the
      # edge coming; with a 1 m taper 5 of seed 100's 50 runs crossed it past the lane
      # end (seed 100, runs 0-49, method pcpg). Unit: m; range [1, 500].
      edge_taper: 40.0
      # Most times one run's ego abandons a gap; after that a commitment holds, so the
      # ego does not weave between two lanes (seed 100, runs 0-49, method pcpg). Unit:
      # -; range [0, 100].
      merge_abort_limit: 2
      # Gap acceptance of an ego slower than the car behind the gap (gap_rule's
      # accel): it is taken to speed up at this rate during the lane change, up to
      # that car's speed, instead of keeping its speed; from rest at the stop line a
      # gap ahead of a 15 m/s car then needs 43.5 m, not 52 m (which the 8-40 m gaps
      # never offer, so a stopped ego waited for the whole platoon). 2 m/s^2: the
      # firm, comfortable rate of stop_decel, well inside the 3.5 m/s^2 of the action
      # box along the lane; 0 keeps the speed, the NGSIM rule (seed 100, runs 0-99,
      # method pcpg). Unit: m/s^2; range [0, 10].
      pull_away_accel: 2.0
      # A run lasts at least duration, and longer when its platoon is slow: until the
      # last main-lane car's rear passes the stop line at the platoon's slowest
      # sampled speed, plus this margin, so that an ego that waits for the whole
      # platoon can still merge behind it. The slowest speed since the last car
      # follows the slower ones ahead (follow_range): at its own sampled speed seed
      # 0's runs 12 and 319 (looked at for the mechanism only) ended 0.5-1.5 s after
      # the waiting ego accepted the road behind. 6 s is the 3 s lane change plus the
      # 0.5 s headway asked behind that car and room for it to have slowed on the way
      # (HighwayMergeScenario.run_steps); 0: every run lasts duration (seed 100, runs
      # 0-99, method pcpg). Unit: s; range [0, 60].
      pass_margin: 6.0
      # Lining up with the open road ahead of the first main-lane car: the target
      # point is line_up_gap beyond its front (not the middle of a line_up_gap gap,
      # 9.8 m beyond), and the ego races for a gap ahead only when, at
      # line_up_speed_max, it gets level with it before the point from which
      # stop_decel no longer lets it keep that gap's speed and stop at the stop line
      # (MergingEgo.reachable); it gives the open road ahead up for a gap behind when
      # it no longer gets level so with the point where the gap rule would accept it
      # (MergingEgo._out_of_reach). Without it the ego raced for the open road ahead
      # of a first car beside it, approached the 9.8 m point ever more slowly
      # (line_up_time), gave it up when the speed cap fell below that speed (seed
      # 101's run 47: at 110 m, 1.9 m short of the lag headway) and braked for a gap
      # far behind: it reached the stop line slow with the platoon still passing,
      # merged at the lane end, abandoned the gap and ran past it. Off: the policy as
      # before (chosen on seed 101, method pcpg: on its runs 0-299 without it 299/300
      # merged, 1 off the road; with it 300/300 merged, none off the road, 0
      # collisions, 0 of 14682 Theorem 2 ticks broken). Unit: -; range true/false.
      ahead_target: true
      # Car following in the main lane, within this bumper-to-bumper distance: a
      # merged ego's desired speed is ego_speed, raised to the speed of a faster car
      # behind it (at most line_up_speed_max) and lowered to that of a slower car
      # ahead (MergingEgo.flow_speed); a main-lane driver's is its sampled one,
      # lowered to that of a slower car ahead in its lane, the merged ego included
      # (Attending). 30 m is 2 s at 15 m/s, about twice a 1 s headway; 0: no
      # following. Without it a fast main-lane driver with a high theta drove through
      # the slower car ahead of it, and a merged ego squeezed between a slower leader
      # and a closing follower swerved right past the lane end, where there is no
      # road: 5 of seed 100's runs 0-49 without it, 0 of its runs 0-99 with it (method
      # pcpg). Unit: m; range [0, 500].
      follow_range: 30.0
