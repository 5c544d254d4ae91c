"""bumpers_ros.route."""
