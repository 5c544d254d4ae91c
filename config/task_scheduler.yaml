# Parameters of the task_scheduler node (DESIGN.md section 8; docs/scheduler.md).
# ros2 run bumpers_ros task_scheduler --ros-args --params-file config/task_scheduler.yaml
task_scheduler:
  ros__parameters:
    improve: true             # 2-opt / Or-opt pure places problems after the search
    propagate: true           # temporal constraint propagation before the search (7.2.1)
    max_problem_bytes: 2000000  # larger problem texts are refused with an event
