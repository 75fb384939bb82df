description: |
  Admittance control (002 §16.2, 003 ch. 9) of planar_2r against a compliant plane (5000 N/m,
  50 N s/m) rotated by 45 deg through o_e(0) = [1, 0], the tip starting on it. The admittance
  model M_a ë_c + D_a ė_c + K_a e_c = F_r (M_a = 5 kg, D_a = 100 N s/m, K_a = 500 N/m per axis)
  turns the measured force into the displaced reference r_c = r_d + e_c (published on
  controller/estimate), tracked by an inner position loop (K_P = 2500 1/s^2, K_D = 100 1/s).
  r_d is 2 cm into the plane: at rest r = r_d + K_a^-1 F_r = r_E.
robot: planar_2r
duration: 2.0
record: [/joint_states, /joint_commands, ft_sensor/wrench, ground_truth/contact, controller/ee_pose,
         controller/estimate]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
      initial_position: [0.6093853080307949, -1.8754889808102941]
      contact:
        model: explicit
        surfaces: [wall]
        surface:
          wall: {shape: plane, position: [1.0, 0.0, 0.0], rpy: [0.0, -0.7853981633974483, 0.0],
                 stiffness: 5000.0, damping: 50.0}
      ft_sensor: {link: tip}
    required: true
  - module: controller
    name: controller
    parameters:
      law: admittance
      gains: {mass: [5.0], kd: [100.0], kp: [500.0], kp_inner: [2500.0], kd_inner: [100.0]}
      # r_d = o_e(0) - 0.02 y_c
      setpoint: {pose: [1.0141421356237310, 0.0, -0.014142135623730951]}
    required: true
