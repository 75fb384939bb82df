description: >-
  Position-based visual servoing of a torque-controlled scara with PD + gravity compensation
  (003 Problems 10.6-10.7): tau = g(q) + J_c^T (K_p e - K_d J_c qd), e = -[R^T t; theta u] from the
  estimated pose of the target (T_{c*,c} = (R, t), the current camera in the desired camera frame),
  J_c the Jacobian of the camera (eye-in-hand on `tool`). The target is a plate with four coloured
  discs (a 0.16 m square centred at world (1.2, 0.8, 0), facing up); the camera (640x480, f = 600 px)
  starts at the scara_ibvs start [1.25, 0.76, 0.6, 0.3] and is regulated to 0.7 m straight above the
  target, yaw 0. K_p, K_d are diagonal: 800 N/m and 500 N s/m on translation, 2 N m/rad and
  0.25 N m s/rad on rotation: the heavy links (tens of kg m^2) need the large translation gains, the
  light wrist (0.01 kg m^2) the small rotation ones, or the 500 Hz sampled loop is unstable on it.
  The law is a regulator: it keeps acting at the goal (stop_threshold 0), where tau = g(q).
robot: scara
duration: 3.0
record: [/joint_states, /joint_commands, /vision/object_pose, /ground_truth/object_pose, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: torque
      initial_position: [-0.20406335748244275, 1.5006889106666443, 0.1, -0.9966255531842017]
      targets: [plate]
      target:
        plate:
          position: [1.2, 0.8, 0.0]
          rpy: [0.0, 0.0, 0.0]
          points: [0.08, 0.08, -0.08, 0.08, -0.08, -0.08, 0.08, -0.08]
          disc_radius: 0.015
          plate_size: [0.24, 0.24]
      camera:
        enabled: true
        rate_hz: 25.0
        width: 640
        height: 480
        fx: 600.0
        fy: 600.0
        cx: 320.0
        cy: 240.0
        link: tool
        xyz: [0.0, 0.0, 0.0]
        rpy: [0.0, 0.0, 0.0]
    required: true
  - module: rc2_vision.nodes.feature_extractor_node
    name: feature_extractor
    parameters:
      colours: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0]
      object_points: [0.08, 0.08, -0.08, 0.08, -0.08, -0.08, 0.08, -0.08]
      disc_radius: 0.015
  - module: rc2_vision.nodes.visual_servo_node
    name: visual_servo
    joint_states_subscriber: true
    parameters:
      law: pbvs
      output: joint_torque
      pd_kp: 800.0
      pd_kd: 500.0
      pd_kp_angular: 2.0
      pd_kd_angular: 0.25
      stop_threshold: 0.0
      desired_pose_xyz: [0.0, 0.0, 0.7]
      desired_pose_rpy: [3.141592653589793, 0.0, 0.0]
      camera_frame: tool
      feature_timeout_s: 0.2
      image_period_s: 0.04
    required: true
