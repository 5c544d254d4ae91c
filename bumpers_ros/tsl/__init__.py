"""bumpers_ros.tsl."""
