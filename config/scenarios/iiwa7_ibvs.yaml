description: >-
  Eye-in-hand image-based visual servoing with a full 6-DOF camera motion (002 §19.2): the camera on
  iiwa7's `tool` flange (optical frame = flange frame) looks down at the sim's disc plate
  (red, green, blue, yellow discs of radius 15 mm, a 0.16 m square on the plane z = 0 below the
  goal; one disc per colour, feature order = colour order). The goal configuration
  q* = [0, 0.5, 0, -1.5, 0, 1.15, 0] (camera 0.436 m above the discs) defines the desired
  features; the arm starts at q* + [0.12, -0.08, 0.1, 0.12, -0.1, 0.08, 0.3], a camera offset in all
  six directions (translation and tilt and a turn about the optical axis). visual_servo commands
  qd = -lambda (L J_c(q))^+ (s - s*) (7 joints, the pseudo-inverse resolves the redundancy; L at the
  mean of current and desired features, depths from the estimated pose), one answer per joint
  state, each image's state answered once its features are in. Velocity-commanded arm at 500 Hz,
  320x240 images at 25 Hz.
robot: iiwa7
duration: 3.0
record: [/joint_states, /joint_commands, /vision/features, /vision/object_pose, /vision/camera_twist, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity
      initial_position: [0.12, 0.42, 0.1, -1.38, -0.1, 1.23, 0.3]
      targets: [plate]
      target:
        plate:
          position: [0.5640183837757559, 0.0, 0.0]
          rpy: [0.0, 0.0, 0.0]
          points: [-0.08, -0.08, 0.08, -0.08, 0.08, 0.08, -0.08, 0.08]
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
      object_points: [-0.08, -0.08, 0.08, -0.08, 0.08, 0.08, -0.08, 0.08]
      disc_radius: 0.015
  - module: rc2_vision.nodes.visual_servo_node
    name: visual_servo
    joint_states_subscriber: true
    parameters:
      law: ibvs
      output: joint_velocity
      interaction: mean
      gain: 1.5
      desired_features: [212.42628675828306, 65.05338152200721, 102.3594198903273, 64.8836415783449,
                         102.35941988964356, 175.116358426366, 212.426286757942, 174.94661848371078]
      desired_depth: [0.436]
      object_points: [-0.08, -0.08, 0.08, -0.08, 0.08, 0.08, -0.08, 0.08]
      camera_frame: tool
      feature_timeout_s: 0.2
      image_period_s: 0.04
    required: true
