"""bumpers_ros.sim."""
