"""ccpp_learning: training, DAgger, evaluation and the benchmark; never on the robot."""
