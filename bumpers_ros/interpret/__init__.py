"""bumpers_ros.interpret."""
