"""bumpers_ros.schedule.domains."""
