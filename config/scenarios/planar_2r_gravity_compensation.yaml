description: |
  planar_2r gravity compensation with the exact model (001 Task 1.3, eq. (17)): from q = (0, 0)
  at rest the controller applies tau = g(q) of the true model; the arm stays still for 5 s.
robot: planar_2r
duration: 5.0
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      initial_position: [0.0, 0.0]
      viscous_friction: [0.1, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: gravity_compensation
    required: true
