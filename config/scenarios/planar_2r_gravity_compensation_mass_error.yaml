description: |
  planar_2r gravity compensation with a wrong belief (001 Task 1.3, Figure 5): the controller
  believes m2 = 0.995 kg (true 1 kg), so tau = g_hat(q) is too small and the arm slowly sinks,
  joint 1 moving down.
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
      model.mass_scale: [1.0, 0.995]   # per link: link1 x 1, link2 x 0.995 -> m2 = 0.995 kg
    required: true
