description: |
  003 Problem 9.3 (impedance control in the rotated frame): planar_2r (L1 = 1, L2 = 0.6 m) with the
  tip on a compliant plane (5000 N/m, 50 N s/m) rotated by 45 deg through o_e(0) = [1, 0].
  Impedance with force measurement (002 eqs. (140)-(142)) in the plane's frame: stiff along the
  surface x_c (K = 5000 N/m, omega_n = 31.6 rad/s), compliant along the normal y_c (K = 500 N/m,
  omega_n = 10 rad/s), M = 5 kg, zeta = 0.5 on both. The set-point is 5 cm along x_c and 2 cm into
  the plane: the tip rests at r_E = (K_m + K_e)^-1 (K_m r_d + K_e r_e) (002 eq. (149)), 1.8 mm
  inside the plane with 9.1 N. Free-space variant (the step response of the designed impedance):
  --set sim.contact.surface.wall.stiffness=0.0 --set sim.contact.surface.wall.damping=0.0
robot: planar_2r
duration: 2.0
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
        surfaces: [wall]
        surface:
          wall: {shape: plane, position: [1.0, 0.0, 0.0], rpy: [0.0, -0.7853981633974483, 0.0],
                 stiffness: 5000.0, damping: 50.0}
      ft_sensor: {link: tip}
    required: true
  - module: controller
    name: controller
    parameters:
      law: impedance
      # per axis of the impedance frame (= the plane's): x_c (along the surface), y_c (the normal)
      gains: {frame_rpy: [0.0, -0.7853981633974483, 0.0], mass: [5.0, 5.0], kp: [5000.0, 500.0],
              kd: [158.11388300841898, 50.0]}
      # r_d = o_e(0) + 0.05 x_c - 0.02 y_c
      setpoint: {pose: [1.0494974746830583, 0.0, 0.021213203435596427]}
    required: true
