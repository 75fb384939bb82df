"""rc2_sim: the pybullet simulator of rc2.

Pure layer (no ROS): :mod:`rc2_sim.physics` (the robot in a private pybullet world, exact to
Pinocchio), :mod:`rc2_sim.faults` (actuator faults, 002 §20.1), :mod:`rc2_sim.camera` (pinhole
camera and rendering), :mod:`rc2_bringup.benchmarks.sim` (``rc2 bench sim``). Node layer: ``rc2_sim.nodes.sim_node``
(``rc2 sim``) and ``rc2_sim.nodes.echo_controller`` (the bench's lockstep partner).
"""
