description: |
  Force control with an inner position loop (003 ch. 9) on the redundant planar_3r: a vertical
  compliant wall (5000 N/m, 50 N s/m, outward normal -x) 1 cm ahead of the tip; the PI force loop
  (K_F = 0.001 m/N, K_I = 0.01 m/(N s)) displaces the position set-point until the tip pushes with
  f_d = 15 N along +x (no force along z); the self-motion is damped in the null space of J.
  Contact never made: --set sim.contact.surface.wall.stiffness=0.0 --set controller.gains.max_offset=0.05
  (the force loop saturates at max_offset, short of the arm's full reach; saturated_steps on /diagnostics).
robot: planar_3r
duration: 2.0
record: [/joint_states, /joint_commands, ft_sensor/wrench, ground_truth/contact, controller/ee_pose, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
      initial_position: [0.4, -0.5, -0.4]   # tip at (1.39682, 0, -0.09492)
      contact:
        model: explicit
        surfaces: [wall]
        surface:
          wall: {shape: plane, position: [1.4068238600000000, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0],
                 stiffness: 5000.0, damping: 50.0}
      ft_sensor: {link: tip}
    required: true
  - module: controller
    name: controller
    parameters:
      law: force_control
      # set-point: the first measured tip position (the default)
      gains: {inner: position, force: [15.0, 0.0], kf: [0.001], ki: [0.01], kp: [2500.0], kd: [100.0]}
    required: true
