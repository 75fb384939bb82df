"""ROS 2 node wrappers (thin: topics and parameters only)."""
