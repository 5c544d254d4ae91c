"""ROS 2 nodes: the only package that imports rclpy; each node is a thin shell over a core."""
