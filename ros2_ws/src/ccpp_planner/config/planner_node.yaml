planner_node:
  ros__parameters:
    budget: 150          # movement budget of a run, moves (cell steps)
    status_rate: 2.0     # CoverageStatus rate, Hz
    map_frame: odom      # frame of the coverage map
