description: >-
  iiwa7, velocity-commanded, holds the pose of its tool (6-D CLIK, law pose_clik, quaternion
  orientation error, K = 20 1/s) while its self-motion takes it towards a preferred posture:
  q̇ = J^# v + (I - J^# J) q̇_0, q̇_0 = -2 (q - q_posture) (002 eqs. (12)-(15)). The posture differs
  from the start in joints 1, 3 and 5 and cannot be reached at this pose: the arm moves as close as
  the null space allows.
robot: iiwa7
duration: 1.5
record: [/joint_states, /joint_commands, controller/ee_pose, /diagnostics]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      command_mode: velocity
      lockstep_timeout_s: 10.0   # wall; a loaded machine must not turn into a different experiment
      initial_position: [0.1, 0.6, -0.2, -1.2, 0.3, 0.8, 0.1]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pose_clik
      gains:
        kp: [20.0]
        null_space: posture
        null_gain: 2.0
        posture: [0.7, 0.6, -0.8, -1.2, 0.7, 0.8, 0.1]
    required: true
