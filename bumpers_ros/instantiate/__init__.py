"""bumpers_ros.instantiate."""
