description: |
  SCARA pick and place in timed Cartesian segments (003 ch. 4 operational-space trajectories; the
  task of 003 ch. 6, Fig. S6.1: approach above the object, descend, grasp, lift, transfer, descend,
  release, retreat). The planner turns the via frames into rest-to-rest straight SE(3) segments
  (quintic timing, orientation by SLERP; rc2_planning.se3.SE3Segments) published as one
  MultiDOFJointTrajectory; the controller follows position AND orientation with 6-D CLIK (law
  pose_clik, velocity-commanded joints, gains derived from the sampling rate). The tool points down
  (z axis vertical, what a SCARA can hold); the transfer turns it by 90 degrees about the vertical.
  Frames in world [m]: start (1.283, 1.321, 0.75), above the pick point (1.40, 1.10, 0.75), pick
  (1.40, 1.10, 0.60), above the place point (1.00, 1.60, 0.75), place (1.00, 1.60, 0.60).
  Times [s]: approach 0-1.0, descend 1.0-1.5, grasp dwell 1.5-1.8, lift 1.8-2.3, transfer 2.3-3.5,
  descend 3.5-4.0, release dwell 4.0-4.3, retreat 4.3-4.8.
robot: scara
duration: 5.0
record: [/joint_states, /joint_commands, /cartesian_trajectory, controller/ee_pose]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 500.0
      command_mode: velocity
      lockstep_timeout_s: 20.0   # the controller waits for the planner's trajectory before the first answer
      initial_position: [0.4, 0.8, 0.25, 0.0]
    required: true
  - module: trajectory_planner
    name: trajectory_planner
    parameters:
      start.position: [0.4, 0.8, 0.25, 0.0]
      sample_period_s: 0.01
      # x, y, z, qx, qy, qz, qw per via frame (tool z down: Rz(yaw) Rx(pi), yaw 1.2 rad, then 1.2 + pi/2)
      via_poses.poses: [1.40, 1.10, 0.75, 0.825335614909678, 0.564642473395035, 0.0, 0.0,
                        1.40, 1.10, 0.60, 0.825335614909678, 0.564642473395035, 0.0, 0.0,
                        1.40, 1.10, 0.60, 0.825335614909678, 0.564642473395035, 0.0, 0.0,
                        1.40, 1.10, 0.75, 0.825335614909678, 0.564642473395035, 0.0, 0.0,
                        1.00, 1.60, 0.75, 0.184337888173888, 0.982862931940891, 0.0, 0.0,
                        1.00, 1.60, 0.60, 0.184337888173888, 0.982862931940891, 0.0, 0.0,
                        1.00, 1.60, 0.60, 0.184337888173888, 0.982862931940891, 0.0, 0.0,
                        1.00, 1.60, 0.75, 0.184337888173888, 0.982862931940891, 0.0, 0.0]
      via_poses.durations: [1.0, 0.5, 0.3, 0.5, 1.2, 0.5, 0.3, 0.5]
    required: true
  - module: controller
    name: controller
    parameters:
      law: pose_clik
      wait_for_trajectory: true
    required: true
