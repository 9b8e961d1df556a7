# Generated from the parameter dataclasses (scripts/parameters.py): edit those.
/**/planner_node:
  ros__parameters:
    budget: 150  # movement budget of a run, in moves (cell steps); set at run time it becomes the budget of the run in progress
    activate_on_start: true  # configure and activate the lifecycle node at start (ros2 run); false: wait for a lifecycle manager (nav2's lifecycle_manager) to drive configure and activate
    autostart: false  # start covering without waiting for start_coverage (a resumed run waits paused all the same)
    policy: dqn+safety  # planner that picks each move: any registered policy (dqn+safety, the learned planner; dqn-rollout, the network with one step of rollout, fewer moves per cell and slower decisions; warnsdorff-learned, warnsdorff-bt with a learned tie rule, under 0.1 ms a decision; the classical warnsdorff-ties, its ties settled by rollouts at 10-30 ms a decision; known-tour, a tour of the nearest known unvisited cells, the fewest moves on cluttered floors (behind on open lawns), planned while the robot drives (see plan_ahead); known-tour-ties, the same with its tour's ties settled by Warnsdorff's rule; warnsdorff-bt, greedy, boustrophedon-bt, spiral-bt, ...); the safety layer guards every choice
    model_path: ''  # TorchScript policy of the learned planners, or a set by area size 'small.pt@19,large.pt' (the longer side in cells), with optionally a floor player 'floor.pt@floor' (a network) or 'known-tour@floor' (a classical planner) that takes a game over once the known map looks like a building floor; a part 'b.pt+warnsdorff' chooses among the moves of Warnsdorff's rule behind the safety layer; empty: the shipped set, ccpp_dqn.pt up to 17 cells a side, ccpp_v3_scale.pt+warnsdorff above and known-tour-ties on building floors
    plan_ahead: true  # a planner that plans ahead (known-tour and known-tour-ties, also on the shipped set's building floors; a ccpp v4 network, whose tour feature it plans) makes its next plan in a worker process while the robot drives, so that a decision costs no planning; its moves are the same either way
    tie_rule_path: ''  # warnsdorff-learned's tie rule (JSON, from ccpp-train-ties); empty: the shipped warnsdorff_tie_rule.json
    cell_size: 0.5  # coverage cell edge (m), about the robot size
    map_rows: 40  # coverage map rows (along odom y)
    map_cols: 40  # coverage map columns (along odom x)
    map_origin_x: -10.0  # odom x of the map lower-left corner (m)
    map_origin_y: -10.0  # odom y of the map lower-left corner (m)
    clear_after: 3  # free observations in a row that clear an obstacle
    mark_after: 2  # views in a row with obstacle evidence that mark an obstacle
    obstacle_range: 2.0  # obstacle evidence farther than this from the robot is not taken: stereo depth noise grows with the square of the range (m)
    map_frame: odom  # frame of the coverage map and path (REP-105)
    grid_topic: perception/occupancy_grid  # perception grid input topic
    odom_topic: /odom  # nav_msgs/Odometry input topic
    prior_map_topic: ''  # optional OccupancyGrid (map_frame, latched) bounding the area: a cell any part of which is not free (0) on it is outside; empty: none
    keepout_mask_topic: ''  # optional keep-out mask, nav2's keepout filter convention: an OccupancyGrid (map_frame, latched) whose cells > 0 are forbidden; empty: none
    keepout_zones: ''  # keep-out polygons in map_frame metres, as YAML: [[[x, y], [x, y], [x, y]], ...]; a cell any part of which is in one is never entered nor counted
    lawn_only: false  # cover lawn only: ground that perception sees is not lawn (lawn_grid_topic) is outside the area, like a keep-out cell, after mark_after views in a row
    lawn_grid_topic: perception/lawn_grid  # perception's lawn grid (0 lawn, 100 not lawn, base_frame), read with lawn_only
    cmd_vel_topic: cmd_vel  # velocity command output topic
    enable_stamped_cmd_vel: false  # publish geometry_msgs/TwistStamped (frame base_frame) instead of Twist: nav2's name and its Jazzy default; ros2_control's diff_drive_controller on Jazzy takes TwistStamped, so set it true there
    control_rate: 20.0  # Twist rate while covering (Hz)
    status_rate: 2.0  # CoverageStatus, map and path rate (Hz)
    odom_timeout: 0.5  # odometry measured longer ago than this (by its stamp) stops the robot, and a grid is placed by odometry no further apart than this around its stamp (s)
    odom_hold_age: 0.25  # a pose measured longer ago than this (by its stamp) is not steered on: the move holds still until a fresher one arrives (s); above the odometry period plus its latency
    perception_timeout: 1.0  # a perception grid older than this stops the robot (s)
    pose_history: 5.0  # odometry kept to place grids at their stamp (s)
    max_linear: 0.4  # largest forward speed (m/s)
    max_angular: 1.0  # largest turn rate (rad/s)
    linear_gain: 1.5  # forward speed per metre to the cell centre (1/s)
    angular_gain: 2.5  # turn rate per radian of heading error (1/s)
    heading_tolerance: 0.08  # heading error that ends a rotation (rad)
    position_tolerance: 0.05  # distance to the cell centre that ends a move (m)
    look_timeout: 2.0  # a target cell still unknown this long after facing it is taken as blocked (s)
    move_timeout: 20.0  # a move not finished after this long is given up and its target taken as blocked (s)
    stall_timeout: 1.5  # a commanded move that makes no odometry progress this long stops, its target taken as blocked (s)
    blocked_clear_views: 10  # free views in a row that clear a cell blocked by a stall or a timeout
    base_frame: base_link  # frame of the perception grids (robot-centred); grids in another frame are dropped
    max_grid_cells: 250000  # perception grids with more cells are dropped
    grid_crop_radius: 6.0  # perception grid cells farther than this from the robot are not fused (m)
    max_stamp_skew: 1.0  # messages stamped further than this from the node clock are dropped (s); replay bags with --clock and use_sim_time
    quaternion_tolerance: 0.01  # odometry orientations whose norm is further than this from 1 are dropped
    state_file: ''  # file the run is saved to; empty: not saved
    save_period: 10.0  # seconds between saves of the run
    resume: false  # continue the run saved in state_file (it waits paused for a resume request)
