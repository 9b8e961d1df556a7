# The real basement SLAM map at robot-sized cells (ccpp-bench --scenarios ... --cell-size 0.5:
# 60 x 60 cells, 844 free cells in the main area). start: [row, col] of the resampled grid, row 0 at
# the top of the image. Start 0 lies at (3.0, -0.25) m in the map frame, where a peer's Spiral-STC
# acceptance test starts; budget = 1.5 x the reachable cells.
- name: basement-peer-start
  map: ../maps/basement/basement.yaml
  start: [47, 54]
  budget: 1266
- name: basement-centre
  map: ../maps/basement/basement.yaml
  start: [36, 43]
  budget: 1266
