"""bumpers_ros: Miller's Bumpers planner (Yale, 1985) on ROS 2 Jazzy."""
