description: |
  planar_2r free swing (001 Task 1.2): released at rest from q = (0, 0) (both links along +x),
  no actuator torque, viscous friction 0.1 N m s/rad on both joints; the arm falls, swings and
  settles hanging (q1 -> -pi/2, q2 -> 0) while its total energy decreases.
robot: planar_2r
duration: 20.0
record: [/joint_states, /joint_commands]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      initial_position: [0.0, 0.0]
      initial_velocity: [0.0, 0.0]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: zero
      publish_reference: false
    required: true
