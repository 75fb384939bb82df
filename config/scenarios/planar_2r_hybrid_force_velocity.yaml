description: |
  003 Problem 9.10: hybrid force/velocity control of planar_2r on a compliant plane (5000 N/m)
  rotated by 45 deg through o_e(0) = [1, 0]: 0.1 m/s along x_c, -50 N along y_c;
  k_Pν = 16, k_Iν = 100, k_Dλ = 16, k_Pλ = 100.
robot: planar_2r
duration: 2.5
record: [/joint_states, /joint_commands, ft_sensor/wrench, ground_truth/contact, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
      # tip at o_e(0) = (1, 0): q2 = -acos(-0.3), q1 = -atan2(0.6 sin q2, 1 + 0.6 cos q2)
      initial_position: [0.6093853080307949, -1.8754889808102941]
      contact:
        model: explicit
        surfaces: [plane]
        surface:
          plane: {shape: plane, position: [1.0, 0.0, 0.0], rpy: [0.0, -0.7853981633974483, 0.0],
                  stiffness: 5000.0, damping: 0.0}
      ft_sensor: {link: tip}
    required: true
  - module: controller
    name: controller
    parameters:
      law: hybrid_force_velocity
      gains: {contact_rpy: [0.0, -0.7853981633974483, 0.0], force_axes: z, force: [-50.0], stiffness: 5000.0,
              kp_v: 16.0, ki_v: 100.0, kd_f: 16.0, kp_f: 100.0, velocity: [0.1], ramp_s: 0.5}
    required: true
