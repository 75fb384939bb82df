description: >-
  003 Problems 10.4-10.5 on rendered images: scara holds the manual's camera pose
  x_c(0) = [1, 1, 0.5, pi/4] (exact gravity compensation, the arm stays still; camera on `tool`,
  640x480, f = 600 px, 25 Hz) and looks at the segment target of 003 P10.5: two discs P1 (green), P2 (red), 0.1 m apart,
  joined by a dark bar, placed at the manual's relative object pose x_c,o = [-0.1, 0.1, 0.6, -pi/3]. feature_extractor estimates the
  4-DOF pose with the inverse image Jacobian, K_s = 160 I_4, T_s = 1 ms, 30 iterations per image
  from x_hat(0) = [0, 0, 1, 0] and warm-started after: the first image's estimate already has ~0.5 %
  of the initial error left, the following ones converge to x_c,o. (Feature order = colour
  order: P2 first, as object_points lists them.)
robot: scara
duration: 1.0
record: [/joint_states, /vision/features, /vision/object_pose, /ground_truth/object_pose, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      initial_position: [0.0, 1.5707963267948966, 0.0, -0.7853981633974483]
      targets: [segment]
      target:
        segment:
          position: [1.0, 0.8585786437626904, -0.1]  # P1, in the world
          rpy: [0.0, 0.0, 1.8325957145940461]  # x along P1 -> P2, z up (facing the camera)
          points: [0.1, 0.0, 0.0, 0.0]  # red disc = P2, green disc = P1
          disc_radius: 0.01
          plate_size: [0.3, 0.1]
          segment: [0, 1]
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
  - module: controller
    name: controller
    parameters:
      law: gravity_compensation
    required: true
  - module: rc2_vision.nodes.feature_extractor_node
    name: feature_extractor
    parameters:
      colours: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
      object_points: [0.1, 0.0, 0.0, 0.0]
      pose_method: iterative_points
      pose_gain: 160.0
      pose_dt: 0.001
      pose_iterations: 30
      pose_initial: [0.0, 0.0, 1.0, 0.0]
      disc_radius: 0.01
