description: |
  iiwa7 gravity compensation with the exact model (001 Task 1.3 on the 7-DOF arm): from a bent
  posture at rest the controller applies tau = g(q) of the believed (= true) model; the arm stays
  still for 1 s.
robot: iiwa7
duration: 1.0
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: gravity_compensation
    required: true
