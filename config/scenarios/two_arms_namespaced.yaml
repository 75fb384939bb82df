description: |
  Two planar_2r arms side by side in one ROS graph, isolated by namespaces: /left and /right each
  run their own simulator and PD + gravity controller (002 eq. (93)) to their own set-point. Every
  topic of a robot lives under its namespace (relative names); only the left simulator drives
  /clock, the right one keeps its clock in /right/clock. No message crosses from one to the other.
robot: planar_2r
duration: 2.0
record: [/left/joint_states, /left/joint_commands, /left/controller/reference,
         /right/joint_states, /right/joint_commands, /right/controller/reference]
nodes:
  - module: sim
    name: sim
    namespace: left
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.0, 0.0]
    required: true
  - module: controller
    name: controller
    namespace: left
    parameters:
      law: pd_gravity
      gains: {kp: [200.0, 100.0], kd: [30.0, 20.0]}
      setpoint: {position: [0.8, -0.6]}
    required: true
  - module: sim
    name: sim
    namespace: right
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
      initial_position: [0.0, 0.0]
    required: true
  - module: controller
    name: controller
    namespace: right
    parameters:
      law: pd_gravity
      gains: {kp: [200.0, 100.0], kd: [30.0, 20.0]}
      setpoint: {position: [-0.4, 1.2]}
    required: true
