description: >-
  Eye-to-hand image-based visual servoing on scara (002 §19.2, with the camera fixed in the world):
  a camera at world (1.2, 0.8, 0) looks straight up (optical z = world +z) at a target the arm
  carries, a plate with four coloured discs (red, green, blue, yellow: a 0.12 m square) 5 mm below
  the `tool` frame, facing down. From the start of scara_ibvs (tool at [1.25, 0.76, 0.6, 0.3]) IBVS
  drives the tool to [1.2, 0.8, 0.65, 0], where the discs project to the desired features (pinhole,
  320x240, f = 300 px, depth 0.645 m). feature_extractor finds one disc per colour (order = colour
  order) and the target's pose; visual_servo (camera_mount: world) uses the equivalent camera twist of
  the fixed camera relative to the target, J_eq(q) = -J_c(q) of a camera frozen to the tool at its
  current relative pose, and commands qd = -lambda (L J_eq(q))^+ (s - s*) (L at the mean of current
  and desired features, current depths from the pose). lambda = 1.5 1/s: the error falls as about
  exp(-1.5 t). Images at 25 Hz of sim time, each answered from its own state on (image_period_s).
robot: scara
duration: 3.0
record: [/joint_states, /joint_commands, /vision/features, /vision/object_pose, /vision/camera_twist,
         /ground_truth/object_pose, /diagnostics]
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
          link: tool
          position: [0.0, 0.0, 0.005]
          rpy: [0.0, 0.0, 0.0]
          points: [0.06, 0.06, -0.06, 0.06, -0.06, -0.06, 0.06, -0.06]
          disc_radius: 0.012
          plate_size: [0.2, 0.2]
      camera:
        enabled: true
        rate_hz: 25.0
        width: 320
        height: 240
        fx: 300.0
        fy: 300.0
        cx: 160.0
        cy: 120.0
        link: ""
        xyz: [1.2, 0.8, 0.0]
        rpy: [0.0, 0.0, 0.0]
    required: true
  - module: rc2_vision.nodes.feature_extractor_node
    name: feature_extractor
    parameters:
      colours: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0]
      object_points: [0.06, 0.06, -0.06, 0.06, -0.06, -0.06, 0.06, -0.06]
      disc_radius: 0.012
  - module: rc2_vision.nodes.visual_servo_node
    name: visual_servo
    joint_states_subscriber: true
    parameters:
      law: ibvs
      output: joint_velocity
      interaction: mean
      gain: 1.5
      desired_features: [187.90697674418618, 92.09302325581399, 132.09302325581405, 92.09302325581403,
                         132.09302325581405, 147.90697674418612, 187.90697674418618, 147.90697674418607]
      desired_depth: [0.645]
      object_points: [0.06, 0.06, -0.06, 0.06, -0.06, -0.06, 0.06, -0.06]
      camera_mount: world
      camera_frame: tool
      camera_xyz: [1.2, 0.8, 0.0]
      camera_rpy: [0.0, 0.0, 0.0]
      feature_timeout_s: 0.2
      image_period_s: 0.04
    required: true
