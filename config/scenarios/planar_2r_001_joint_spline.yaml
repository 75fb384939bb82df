description: >-
  001 Task 2: the planar_2r arm as a velocity-commanded robot, i.e. a torque robot behind the
  simulator's inner PD velocity loop with gravity compensation (001 eqs. (18)-(23), the simulator's
  default gains: those of 001 eq. (24) were tuned for ode45), joint friction 0.1, 500 Hz. The controller sends the
  joint velocity of a joint-space cubic spline from (-0.5, 0.5) to (0.8, 1.2) rad in 2 s, without
  position feedback: "by keeping the joint velocity accurate, the trajectory in angular position is
  also followed".
robot: planar_2r
duration: 2.5
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity_pd
      initial_position: [-0.5, 0.5]
      viscous_friction: [0.1, 0.1]
      # no velocity_pd.* here: the simulator's default loop gains, from which (with this friction)
      # tests/integration/test_kinematic_scenarios.py derives the position lag it allows
    required: true
  - module: controller
    name: controller
    parameters:
      law: kinematic_joint
      gains: {path: joint_cubic, goal: [0.8, 1.2], duration: 2.0, kp: [0.0]}
    required: true
