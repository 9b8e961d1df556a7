# Parameters of the demo's closed loop (sim_node + perception_node + planner_node) on the
# bundled small garden: 8 x 8 cells of 0.5 m. Read by ccpp-demo; each node's section is passed to
# that node as --ros-args -p name:=value.
sim_node:
  world: small_garden.txt      # in share/ccpp_sim/worlds/
  start_x: 0.25
  start_y: 0.25
  cloud_rate: 5.0
  cloud_width: 320
  cloud_height: 180
perception_node: {}
planner_node:
  map_rows: 8
  map_cols: 8
  map_origin_x: 0.0
  map_origin_y: 0.0
  autostart: true
  budget: 120
  max_linear: 1.0
  max_angular: 3.0
  linear_gain: 4.0
  angular_gain: 5.0
  save_period: 1.0
