"""rc2_control: dynamic model, control laws, redundancy, collision detection, mobile-robot control.

The modules at this level are the pure layer (numpy/Pinocchio, no ROS); ``rc2_control.nodes``
holds the rclpy wrappers.
"""
