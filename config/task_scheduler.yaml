# Parameters of the task_scheduler node (docs/scheduler.md; docs/scheduler.md).
# ros2 run bumpers_ros task_scheduler --ros-args --params-file config/task_scheduler.yaml
# All of them may be changed with `ros2 param set` while the node runs; a bad value is refused
# with the reason. They apply to problems that arrive after the change.
task_scheduler:
  ros__parameters:
    improve: true             # 2-opt / Or-opt pure places problems after the search
    propagate: true           # temporal constraint propagation before the search (7.2.1)
    max_problem_bytes: 2000000  # larger messages on either input are refused (1..1e8)
    time_limit: 60.0          # s of wall time one solve may take; 0 = no limit
    max_queue: 10             # problems that may wait while one is solved; more are refused
