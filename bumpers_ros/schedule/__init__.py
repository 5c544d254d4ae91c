"""bumpers_ros.schedule."""
