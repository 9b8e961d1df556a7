# State of a coverage run, published by planner_node at a fixed rate.
# Cell counts are in coverage-map cells (robot-sized squares, see planner_node's cell_size).

# stamp: time of the status; frame_id: the frame of the coverage map (odom).
std_msgs/Header header

# Run states.
uint8 STATE_IDLE = 0       # waiting for a start request
uint8 STATE_COVERING = 1   # deciding and driving moves
uint8 STATE_PAUSED = 2     # paused by request; zero velocity is commanded
uint8 STATE_DONE = 3       # no reachable known free cell unvisited and no frontier left, or budget spent
uint8 STATE_STOPPED = 4    # stopped for a safety reason (see reason); zero velocity is commanded
uint8 state

# Why the planner is in its state, human-readable: empty while covering, e.g.
# 'odometry stale for 0.62 s', 'budget spent', 'complete'.
string reason

# covered_cells / (reachable_known_cells + frontier_cells), in [0, 1]; 0 while nothing is known.
# It is 1 only when the run is complete: never while a frontier remains.
float32 coverage_ratio

# True only when no reachable known free cell is unvisited and no frontier remains (the run's
# "complete"); a run that ends on its budget or boxed in is done but not complete.
bool complete

# Cells the robot has visited (the start cell included).
uint32 covered_cells

# Cells known to be free (visited or not).
uint32 known_free_cells

# Known free cells connected to the robot's cell through known free cells.
uint32 reachable_known_cells

# The frontier: unknown cells next to a reachable known free cell (still to be seen).
uint32 frontier_cells

# Moves decided and driven so far (each move is one cell step; a blocked move counts too).
uint32 moves_made

# Moves that ended on a cell that was already visited.
uint32 revisits

# Moves left before the movement budget is spent.
uint32 budget_left
