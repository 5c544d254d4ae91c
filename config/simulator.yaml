# Parameters of the `simulator` node (docs/design.md, docs/simulator.md); the node's defaults come
# from this file, and `--ros-args --params-file` or `-p name:=value` override them.
# The shared parameters map, robot and seed are declared by every node (see docs/design.md).
# `ros2 param set` may change real_time_factor, sonar_rate and state_rate while the node runs
# (a bad value is refused with the reason); every other parameter is read-only (read at start).
simulator:
  ros__parameters:
    real_time_factor: 1.0     # sim seconds per wall second (tests and benchmarks run it far above 1)
    step: 0.02                # s of sim time per simulation step (fixed)
    start: ''                 # place name or "x,y,yaw" in the true world; '' = the map's robot_start
    uncertain_amounts: ''     # true amount of uncertain groups, "corridors=0.7,annex=-0.3" (metres);
                              # groups not named are drawn from the seed inside their range
    gui: false                # PyBullet GUI window instead of DIRECT (needs a display)
    sonar_rate: 0.0           # periodic pings per second of sim time; 0 = only on /robot/ping
    state_rate: 20.0          # Hz (sim time) of /robot/joint_states, /sim/ground_truth and
                              # /sim/true_joint_states; at most once a wall_period tick
    wall_period: 0.004        # s of wall time between simulation ticks (each runs rtf * period of sim);
                              # commands apply and counters go out once a tick, so at RTF 20 a
                              # tick of 0.01 s (0.2 s of sim) lagged the interpreter's servo enough
                              # to put second_left's turn into a wall (seeds 0, 3)
    max_tick: 0.1             # s of sim time one tick may run at most: the tick period is
                              # min(wall_period, max_tick / real_time_factor), and a late tick
                              # (a loaded machine) slows the sim instead of jumping (seed 0 at
                              # RTF 50 with 0.2 s ticks collided in the second_left turn)
    clock_rate: 50.0          # Hz of wall time at most for /clock (sim time for use_sim_time
                              # nodes): each one costs every such node a callback, so one per
                              # 4 ms tick kept the idle planner nodes 12 % busy each
