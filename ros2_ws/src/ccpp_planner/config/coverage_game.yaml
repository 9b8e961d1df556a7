# Reward terms of the coverage game (thesis names), used by training and reported by the benchmark.
rewards:
  r_coverage: 1.0    # a move onto a never-visited cell
  r_obstacle: -1.0   # a bump: a move into an obstacle or across the border (the robot stays)
  r_movement: -0.1   # every move
  r_end: -5.0        # once, when the budget is spent before full coverage
