"""planner_node's parameters, documented once (config/planner_node.yaml is generated from them)."""

from dataclasses import dataclass

from ccpp_common.parameters import parameter


@dataclass
class PlannerParameters:
    """Parameters of planner_node."""

    budget: int = parameter(150, 'movement budget of a run, in moves (cell steps); set at run '
                            'time it becomes the budget of the run in progress', 1, 1000000)
    activate_on_start: bool = parameter(
        True, 'configure and activate the lifecycle node at start (ros2 run); false: wait for a '
        "lifecycle manager (nav2's lifecycle_manager) to drive configure and activate",
        read_only=True)
    autostart: bool = parameter(False, 'start covering without waiting for start_coverage (a '
                                'resumed run waits paused all the same)', read_only=True)
    policy: str = parameter('dqn+safety', 'planner that picks each move: any registered policy '
                            '(dqn+safety, the learned planner; dqn-rollout, the network with one '
                            'step of rollout, fewer moves per cell and slower decisions; '
                            'warnsdorff-learned, warnsdorff-bt with a learned tie rule, under '
                            '0.1 ms a decision; the classical warnsdorff-ties, its ties settled '
                            'by rollouts at 10-30 ms a decision; known-tour, a tour of the '
                            'nearest known unvisited cells, the fewest moves on cluttered floors '
                            '(behind on open lawns), planned while the robot drives (see '
                            "plan_ahead); known-tour-ties, the same with its tour's ties "
                            "settled by Warnsdorff's rule; warnsdorff-bt, "
                            'greedy, boustrophedon-bt, '
                            'spiral-bt, ...); the safety layer guards every choice',
                            read_only=True)
    model_path: str = parameter('', 'TorchScript policy of the learned planners, or a set by '
                                "area size 'small.pt@19,large.pt' (the longer side in cells), "
                                "with optionally a floor player 'floor.pt@floor' (a network) or "
                                "'known-tour@floor' (a classical planner) that takes a game over "
                                'once the known map looks like a building floor; a part '
                                "'b.pt+warnsdorff' chooses among the moves of Warnsdorff's rule "
                                'behind the safety layer; empty: the shipped set, ccpp_dqn.pt up '
                                'to 17 cells a side, ccpp_v3_scale.pt+warnsdorff above and '
                                'known-tour-ties on building floors',
                                read_only=True)
    plan_ahead: bool = parameter(True, 'a planner that plans ahead (known-tour and '
                                 'known-tour-ties, also on the '
                                 "shipped set's building floors; a ccpp v4 network, whose tour "
                                 'feature it plans) makes its next plan in '
                                 'a worker process while the robot drives, so that a decision '
                                 'costs no planning; its moves are the same either way',
                                 read_only=True)
    tie_rule_path: str = parameter('', "warnsdorff-learned's tie rule (JSON, from "
                                   'ccpp-train-ties); empty: the shipped '
                                   'warnsdorff_tie_rule.json', read_only=True)
    cell_size: float = parameter(0.5, 'coverage cell edge (m), about the robot size', 0.05, 5.0,
                                 read_only=True)
    map_rows: int = parameter(40, 'coverage map rows (along odom y)', 1, 4000, read_only=True)
    map_cols: int = parameter(40, 'coverage map columns (along odom x)', 1, 4000,
                              read_only=True)
    map_origin_x: float = parameter(-10.0, 'odom x of the map lower-left corner (m)',
                                    -1e6, 1e6, read_only=True)
    map_origin_y: float = parameter(-10.0, 'odom y of the map lower-left corner (m)',
                                    -1e6, 1e6, read_only=True)
    clear_after: int = parameter(3, 'free observations in a row that clear an obstacle', 1, 1000)
    mark_after: int = parameter(2, 'views in a row with obstacle evidence that mark an obstacle',
                                1, 100)
    obstacle_range: float = parameter(2.0, 'obstacle evidence farther than this from the robot '
                                      'is not taken: stereo depth noise grows with the square '
                                      'of the range (m)', 0.3, 20.0)
    map_frame: str = parameter('odom', 'frame of the coverage map and path (REP-105)',
                               read_only=True)
    grid_topic: str = parameter('perception/occupancy_grid', 'perception grid input topic',
                                read_only=True)
    odom_topic: str = parameter('/odom', 'nav_msgs/Odometry input topic', read_only=True)
    prior_map_topic: str = parameter('', 'optional OccupancyGrid (map_frame, latched) bounding '
                                     'the area: a cell any part of which is not free (0) on it '
                                     'is outside; empty: none', read_only=True)
    keepout_mask_topic: str = parameter('', "optional keep-out mask, nav2's keepout filter "
                                        'convention: an OccupancyGrid (map_frame, latched) whose '
                                        'cells > 0 are forbidden; empty: none', read_only=True)
    keepout_zones: str = parameter('', 'keep-out polygons in map_frame metres, as YAML: '
                                   '[[[x, y], [x, y], [x, y]], ...]; a cell any part of which '
                                   'is in one is never entered nor counted', read_only=True)
    lawn_only: bool = parameter(
        False, 'cover lawn only: ground that perception sees is not lawn (lawn_grid_topic) is '
        'outside the area, like a keep-out cell, after mark_after views in a row', read_only=True)
    lawn_grid_topic: str = parameter('perception/lawn_grid', "perception's lawn grid (0 lawn, "
                                     '100 not lawn, base_frame), read with lawn_only',
                                     read_only=True)
    cmd_vel_topic: str = parameter('cmd_vel', 'velocity command output topic', read_only=True)
    enable_stamped_cmd_vel: bool = parameter(
        False, "publish geometry_msgs/TwistStamped (frame base_frame) instead of Twist: nav2's "
        "name and its Jazzy default; ros2_control's diff_drive_controller on Jazzy takes "
        'TwistStamped, so set it true there', read_only=True)
    control_rate: float = parameter(20.0, 'Twist rate while covering (Hz)', 1.0, 200.0,
                                    read_only=True)
    status_rate: float = parameter(2.0, 'CoverageStatus, map and path rate (Hz)', 0.1, 50.0,
                                   read_only=True)
    odom_timeout: float = parameter(0.5, 'odometry measured longer ago than this (by its stamp) '
                                    'stops the robot, and a grid is placed by odometry no '
                                    'further apart than this around its stamp (s)', 0.01, 60.0)
    odom_hold_age: float = parameter(0.25, 'a pose measured longer ago than this (by its stamp) '
                                     'is not steered on: the move holds still until a fresher '
                                     'one arrives (s); above the odometry period plus its '
                                     'latency', 0.005, 60.0)
    perception_timeout: float = parameter(1.0, 'a perception grid older than this stops the '
                                          'robot (s)', 0.01, 60.0)
    pose_history: float = parameter(5.0, 'odometry kept to place grids at their stamp (s)',
                                    0.1, 120.0)
    max_linear: float = parameter(0.4, 'largest forward speed (m/s)', 0.01, 5.0)
    max_angular: float = parameter(1.0, 'largest turn rate (rad/s)', 0.01, 10.0)
    linear_gain: float = parameter(1.5, 'forward speed per metre to the cell centre (1/s)',
                                   0.01, 100.0)
    angular_gain: float = parameter(2.5, 'turn rate per radian of heading error (1/s)',
                                    0.01, 100.0)
    heading_tolerance: float = parameter(0.08, 'heading error that ends a rotation (rad)',
                                         0.001, 1.0)
    position_tolerance: float = parameter(0.05, 'distance to the cell centre that ends a move '
                                          '(m)', 0.001, 1.0)
    look_timeout: float = parameter(2.0, 'a target cell still unknown this long after facing it '
                                    'is taken as blocked (s)', 0.1, 60.0)
    move_timeout: float = parameter(20.0, 'a move not finished after this long is given up and '
                                    'its target taken as blocked (s)', 0.5, 600.0)
    stall_timeout: float = parameter(1.5, 'a commanded move that makes no odometry progress this '
                                     'long stops, its target taken as blocked (s)', 0.2, 30.0)
    blocked_clear_views: int = parameter(10, 'free views in a row that clear a cell blocked by a '
                                         'stall or a timeout', 1, 1000)
    base_frame: str = parameter('base_link', 'frame of the perception grids (robot-centred); '
                                'grids in another frame are dropped', read_only=True)
    max_grid_cells: int = parameter(250000, 'perception grids with more cells are dropped',
                                    1, 100000000)
    grid_crop_radius: float = parameter(6.0, 'perception grid cells farther than this from the '
                                        'robot are not fused (m)', 0.5, 100.0)
    max_stamp_skew: float = parameter(1.0, 'messages stamped further than this from the node '
                                      'clock are dropped (s); replay bags with --clock and '
                                      'use_sim_time', 0.01, 3600.0)
    quaternion_tolerance: float = parameter(0.01, 'odometry orientations whose norm is further '
                                            'than this from 1 are dropped', 1e-6, 0.5)
    state_file: str = parameter('', 'file the run is saved to; empty: not saved', read_only=True)
    save_period: float = parameter(10.0, 'seconds between saves of the run', 0.1, 3600.0)
    resume: bool = parameter(False, 'continue the run saved in state_file (it waits paused for '
                             'a resume request)', read_only=True)
