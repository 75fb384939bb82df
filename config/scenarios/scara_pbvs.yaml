description: >-
  Eye-in-hand position-based visual servoing on scara (003 Problem 10.8 in resolved-velocity form,
  002 §19): the start of scara_ibvs (camera on `tool` at [1.25, 0.76, 0.6, 0.3]) above a target plate with
  four coloured discs (red, green, blue, yellow; radius 15 mm, a 0.16 m square centred at world
  (1.2, 0.8, 0), facing up). feature_extractor estimates the
  square's pose in the camera frame (homography + SVD/Procrustes of 003 S10.1, refined);
  visual_servo drives the camera with v = -lambda R^T t, omega = -lambda theta u, where (R, t) is
  the current camera in the desired camera frame (object 0.7 m straight ahead, its frame upside
  down: rpy (pi, 0, 0)), through qd = J_c(q)^+ [v; omega], the twist of each image held fixed in the world until the
  next (pbvs_hold: world). The camera's origin moves on a straight
  line to [1.2, 0.8, 0.7, 0] with its distance decaying as exp(-1.5 t). 640x480 images at 25 Hz; the
  servo answers each image's state once that image's pose is in (image_period_s).
robot: scara
duration: 3.0
record: [/joint_states, /joint_commands, /vision/object_pose, /ground_truth/object_pose, /vision/camera_twist,
         /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity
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
      output: joint_velocity
      gain: 1.5
      desired_pose_xyz: [0.0, 0.0, 0.7]
      desired_pose_rpy: [3.141592653589793, 0.0, 0.0]
      camera_frame: tool
      feature_timeout_s: 0.2
      image_period_s: 0.04
    required: true
