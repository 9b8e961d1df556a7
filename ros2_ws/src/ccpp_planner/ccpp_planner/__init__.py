"""ccpp_planner: coverage map, coverage game, classical baselines, DQN and the planner node."""
