description: |
  One scenario for any fixed arm: PID (002 eq. (80)) holds the start against gravity with the gains
  the controller derives from the believed model when the scenario gives none (Kp_i = w^2 M_ii(q0),
  Kd_i = 2 zeta w M_ii(q0), Ki_i = w^3 M_ii(q0) / 4, w = 20 rad/s, zeta = 1; rc2_control.gains).
  Runs as it is on planar_2r; `--set sim.robot=iiwa7 --set controller.robot=iiwa7` runs it on iiwa7
  (give sim.initial_position for a start off the upright position).
robot: planar_2r
duration: 2.0
record: [/joint_states, /joint_commands, controller/reference]
nodes:
  - module: sim
    name: sim
    parameters:
      rate_hz: 1000.0
      lockstep_timeout_s: 10.0
    required: true
  - module: controller
    name: controller
    parameters:
      law: pid
    required: true
