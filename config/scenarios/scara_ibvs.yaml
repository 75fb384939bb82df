description: >-
  Eye-in-hand image-based visual servoing on scara (002 §19.2, 003 Problem 10.8 in resolved-velocity
  form): a camera on the `tool` frame (optical frame = tool frame, z down) looks at a target plate
  with four coloured discs (red, green, blue, yellow; radius 15 mm, a 0.16 m square centred at world
  (1.2, 0.8, 0), facing up: the sim node's target.plate). The camera starts at
  [x, y, z, alpha] = [1.25, 0.76, 0.6, 0.3] and is driven to [1.2, 0.8, 0.7, 0] where the discs
  project to the desired features (pinhole model, 320x240, f = 300 px). feature_extractor finds one
  disc per colour (feature order = colour order) and the object pose; visual_servo turns
  qd = -lambda (L J_c(q))^+ (s - s*) (L at the mean of current and desired features, current depths
  from the pose) into velocity commands, one per joint state. With lambda = 1.5 1/s the feature
  error falls by about exp(-1.5 t): to ~1 % in 3 s. Images at 25 Hz of sim time; each image carries
  the stamp of the state it was rendered for, and the servo answers that state only once its
  features are in (image_period_s), so the run does not depend on the machine's speed.
robot: scara
duration: 3.0
record: [/joint_states, /joint_commands, /vision/features, /vision/object_pose, /vision/camera_twist, /diagnostics]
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
        width: 320
        height: 240
        fx: 300.0
        fy: 300.0
        cx: 160.0
        cy: 120.0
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
      law: ibvs
      output: joint_velocity
      interaction: mean
      gain: 1.5
      desired_features: [194.28571428571428, 85.71428571428572, 125.71428571428572, 85.71428571428572,
                         125.71428571428572, 154.28571428571428, 194.28571428571428, 154.28571428571428]
      desired_depth: [0.7]
      object_points: [0.08, 0.08, -0.08, 0.08, -0.08, -0.08, 0.08, -0.08]
      camera_frame: tool
      feature_timeout_s: 0.2
      image_period_s: 0.04
    required: true
