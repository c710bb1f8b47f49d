rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    pcpg.parameters: "planner:\n  accel_max: 3.0\n  assumed_desired_speed: 5.0\n \
      \ assumed_speed_mode: fixed\n  assumed_theta: 1.0\n  comfort_distance: 16.0\n\
      \  delta: 1.0\n  dt: 0.5\n  edge_margin: 1.0\n  edge_weight: 20.0\n  ego_desired_speed:
      5.0\n  enforce_k2: true\n  footprint_circles: 1\n  footprint_margin: 0.5\n \
      \ hard_brake: 0.0\n  horizon_steps: 4\n  k1: 2.94\n  k2: 2.94\n  local_solves:
      2\n  max_iter: 40\n  nash_screen_points: 7\n  omega_filter_tau: 1.0\n  pcca_l0:
      1.0\n  pcca_l1: 2.0\n  pcca_q_pos: 0.1\n  pcca_q_speed: 1.0\n  pcca_qp_solver:
      qrqp\n  pcca_r_accel: 1.0\n  q_lat: 0.1\n  q_lon: 0.0\n  r_lat: 0.05\n  r_lon:
      1.0\n  reach_scale: 1.0\n  reach_set: jerk\n  safe_distance: 4.0\n  safety_substeps:
      4\n  seeds: 24\n  theta_ego: 1.0\n  time_budget: 10.0\nrun:\n  config: bags/oncoming_golden.yaml\n\
      \  lockstep: true\n  method: pg\n  model: planar\n  run: 0\n  scenario_name:
      oncoming\n  seed: 3\n  speed: 1.0\n  timeout: 60.0\nscenario:\n  duration: 15.0\n\
      \  initial_gap: 60.0\n  jerk_limit: 2.94\n  obs_noise_pos: 0.0\n  obs_noise_vel:
      0.0\n  offset_max: 2.0\n  offset_min: 0.2\n  speed: 5.0\n  theta_max: 10.0\n\
      \  theta_min: 1.0\n"
  duration:
    nanoseconds: 14500000000
  files:
  - duration:
      nanoseconds: 14500000000
    message_count: 241
    path: oncoming_pg.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 241
  relative_file_paths:
  - oncoming_pg.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /pcpg/parameters
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 30
    topic_metadata:
      name: /clock
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 30
    topic_metadata:
      name: /ego/odom
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 30
    topic_metadata:
      name: /agents/odom
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 640
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 30
    topic_metadata:
      name: /pcpg/prediction
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: trajectory_msgs/msg/MultiDOFJointTrajectory
      type_description_hash: 
        RIHS01_3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a
  - message_count: 30
    topic_metadata:
      name: /pcpg/corrected_prediction
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: trajectory_msgs/msg/MultiDOFJointTrajectory
      type_description_hash: 
        RIHS01_3a18fd095292a65cfde8833c72985a30af981f3ec44494655c6267262b443a4a
  - message_count: 30
    topic_metadata:
      name: /ego/cmd_accel
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/AccelStamped
      type_description_hash: 
        RIHS01_ef1df9eabae0a708cc049a061ebcddc4e2a5f745730100ba680e086a9698b165
  - message_count: 60
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  version: 9
