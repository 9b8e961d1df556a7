"""The coverage run owns every rule of what the robot does next; the clock is given to it."""

import numpy as np
import pytest

from ccpp_planner.game.grid import FREE, OBSTACLE, RIGHT, UNKNOWN, UP, VISITED
from ccpp_planner.policies.base import Policy
from ccpp_planner.runtime.coverage_map import CoverageMap, Pose2D
from ccpp_planner.runtime.coverage_run import CoverageRun, RunLimits, RunState, STOP

LIMITS = RunLimits(odom_timeout=0.5, odom_hold_age=0.5, perception_timeout=1.0,
                   look_timeout=2.0, move_timeout=20.0)
SEEN_FREE = np.zeros((30, 30), dtype=np.int8)  # a 3 m base_link grid, all seen free
SEEN_ORIGIN = (-1.5, -1.5)


class Always(Policy):
    """A policy that always asks for the same move."""

    def __init__(self, action: int) -> None:
        self.action = action

    def act(self, known, robot, budget_left):
        return self.action


def make_run(action=RIGHT, states=FREE, budget=10, rows=3, cols=3):
    """Return a run on a rows x cols map of 1 m cells, the robot in the centre cell facing +x."""
    run = CoverageRun(CoverageMap(rows, cols, 1.0, 0.0, 0.0), Always(action), budget, LIMITS)
    run.map.states[:] = states
    pose = Pose2D(1.5, 1.5, 0.0)
    feed(run, pose, 0.0, grid=False)
    return run, pose


def feed(run, pose, now, grid=True):
    """Give the run fresh odometry (and, with `grid`, nothing new from perception) at `now`."""
    run.odometry(pose, now)
    run.last_perception = now if grid else run.last_perception
    if not grid and run.last_perception is None:
        run.last_perception = now


def test_nothing_moves_before_start_and_covering_begins_on_start():
    run, pose = make_run()
    assert run.control(0.0).velocity is None and run.state == RunState.IDLE
    assert run.start()[0]
    decision = run.control(0.0)
    assert run.state == RunState.COVERING and run.target == (1, 2)
    assert decision.velocity.linear > 0.0


def test_odometry_older_than_its_timeout_stops_the_robot_and_fresh_odometry_resumes():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    run.last_perception = 10.0  # perception stays fresh: only odometry ages
    assert run.control(0.5).velocity != STOP  # 0.5 s old: not yet stale
    decision = run.control(0.51)
    assert decision.velocity == STOP and run.state == RunState.STOPPED
    assert run.reason == 'odometry stale (0.51 s old)'
    assert decision.events[0].level == 'warning'
    assert run.control(0.6).velocity == STOP  # stopped stays stopped while stale
    run.odometry(pose, 0.7)
    assert run.control(0.7).velocity != STOP and run.state == RunState.COVERING


def test_a_move_holds_still_on_a_pose_older_than_the_hold_age_and_drives_on_a_fresher_one():
    run, pose = make_run()
    run.limits.odom_hold_age = 0.1
    run.start()
    assert run.control(0.0).velocity.linear > 0.0
    run.last_perception = 10.0
    held = run.control(0.15)  # the latest pose is 0.15 s old: where the robot was, not is
    assert held.velocity == STOP and run.odometry_holds == 1
    assert [e.text for e in held.events] == [
        'holding the move: the latest pose is 0.15 s old (odom_hold_age 0.1 s)']
    assert run.state == RunState.COVERING and run.target == (1, 2)  # the move is kept
    assert not run.control(0.16).events  # told once a hold, counted every tick
    assert run.odometry_holds == 2
    run.odometry(pose, 0.2)
    assert run.control(0.2).velocity.linear > 0.0


def test_odometry_that_arrives_late_is_as_old_as_its_stamp():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    run.last_perception = 10.0
    run.odometry(pose, 1.0, stamp=0.4)  # arrived now, measured 0.6 s ago
    assert run.control(1.0).velocity == STOP and run.state == RunState.STOPPED
    assert run.reason == 'odometry stale (0.60 s old)'
    run.odometry(pose, 1.1, stamp=1.3)  # stamped ahead of the clock: counts from its arrival
    assert run.last_odometry == 1.1
    assert run.control(1.1).velocity.linear > 0.0 and run.state == RunState.COVERING


def test_perception_older_than_its_timeout_stops_the_robot():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    run.odometry(pose, 1.01)
    assert run.control(1.01).velocity == STOP
    assert run.reason == 'perception stale (1.01 s old)'


def test_an_unknown_target_is_faced_and_waited_for_then_given_up_after_the_look_timeout():
    run, pose = make_run(states=UNKNOWN)
    run.map.states[1, 1] = VISITED
    run.start()
    for now in (0.0, 1.0, 2.0):
        feed(run, pose, now)
        assert run.control(now).velocity == STOP, 'never drive towards an unknown cell'
        assert run.target == (1, 2)
    feed(run, pose, 2.01)
    decision = run.control(2.01)
    assert decision.velocity == STOP and run.target is None
    assert run.map.states[1, 2] == OBSTACLE
    assert 'stays unseen' in decision.events[0].text


def test_a_move_not_finished_within_the_move_timeout_is_given_up_and_its_cell_blocked():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    for now in range(1, 21):  # it moves to and fro (no stall), but never gets there
        feed(run, Pose2D(1.5 + 0.04 * (now % 2), 1.5, 0.0), float(now))
        assert run.control(float(now)).velocity != STOP, now
    feed(run, pose, 20.01)
    decision = run.control(20.01)
    assert decision.velocity == STOP and run.map.states[1, 2] == OBSTACLE
    assert 'timed out' in decision.events[0].text


def test_an_obstacle_seen_in_the_target_cell_stops_the_move_and_the_next_move_avoids_it():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    assert run.target == (1, 2)
    run.map.states[1, 2] = OBSTACLE  # perception saw a box appear there
    feed(run, pose, 0.1)
    decision = run.control(0.1)
    assert decision.velocity == STOP and run.target is None
    run.control(0.15)
    assert run.target is not None and run.target != (1, 2)


def test_a_move_into_a_known_obstacle_is_replaced_by_the_path_to_the_nearest_unvisited_cell():
    run, pose = make_run(action=UP)
    run.map.states[0, 1] = OBSTACLE
    run.map.states[1, 1] = VISITED
    run.start()
    run.control(0.0)
    assert run.target is not None and run.map.states[run.target] == FREE


def test_arriving_in_the_target_cell_marks_it_visited_and_counts_the_move():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    arrived = Pose2D(2.5, 1.5, 0.0)
    feed(run, arrived, 0.5)
    assert run.control(0.5).velocity == STOP
    assert run.robot == (1, 2) and run.counters.path == [(1, 1), (1, 2)]
    assert run.map.states[1, 2] == VISITED and run.counters.moves_made == 1
    assert run.target is None and run.counters.revisits == 0


def test_pause_stops_covering_until_resume_and_is_refused_when_idle():
    run, pose = make_run()
    assert run.pause() == (False, 'cannot pause while idle')
    run.start()
    run.control(0.0)
    assert run.pause()[0] and run.state == RunState.PAUSED and run.target is None
    assert run.control(0.1).velocity is None
    assert not run.pause()[0]
    assert run.resume()[0] and run.state == RunState.COVERING
    assert not run.resume()[0]


def test_the_run_ends_complete_when_no_reachable_cell_is_left_and_refuses_a_second_start():
    run, pose = make_run(states=VISITED)
    run.map.states[0, :] = OBSTACLE
    run.start()
    decision = run.control(0.0)
    assert decision.run_ended and run.state == RunState.DONE and run.reason == 'complete'
    assert run.start() == (False, 'area already covered: reset first')


def test_the_run_ends_when_the_budget_is_spent():
    run, pose = make_run(budget=1)
    run.start()
    run.control(0.0)
    feed(run, Pose2D(2.5, 1.5, 0.0), 0.5)
    run.control(0.5)
    decision = run.control(0.6)
    assert decision.run_ended and run.reason == 'budget spent'


def test_a_prior_map_keeps_the_run_inside_its_free_cells():
    run, pose = make_run()
    prior = np.full((30, 30), 100, dtype=np.int8)  # 0.1 m cells, row 0 at y = 0
    prior[10:20, :] = 0  # free: the middle row band, y in [1, 2) m
    run.bound_by_prior(prior, 0.1, (0.0, 0.0))
    assert (run.map.states[[0, 2]] == OBSTACLE).all() and (run.map.states[1] != OBSTACLE).all()
    run.reset(keep_obstacles=False, budget=10)
    assert (run.map.states[[0, 2]] == OBSTACLE).all(), 'outside the prior area stays blocked'


def test_a_saved_run_resumes_paused_with_its_map_path_and_counters(tmp_path):
    run, pose = make_run()
    run.start()
    run.control(0.0)
    feed(run, Pose2D(2.5, 1.5, 0.0), 0.5)
    run.control(0.5)
    run.save(tmp_path / 'run.npz')
    again, _ = make_run(states=UNKNOWN)
    again.load(tmp_path / 'run.npz')
    assert (again.map.states == run.map.states).all()
    assert again.counters == run.counters and again.robot == (1, 2)
    assert again.state == RunState.PAUSED and again.reason == 'resumed'


def test_a_run_file_of_another_version_is_refused_naming_the_file(tmp_path):
    run, _ = make_run()
    path = tmp_path / 'old.npz'
    np.savez(path, version=1, counters=np.zeros(4), path=np.zeros((0, 2)), **run.map.to_state())
    with pytest.raises(ValueError, match='old.npz: version 1'):
        run.load(path)


def test_a_commanded_move_that_makes_no_progress_stops_after_the_stall_time():
    run, pose = make_run()
    run.start()
    assert run.control(0.0).velocity.linear > 0
    for now in (0.5, 1.0, 1.5):  # odometry fresh, but the robot does not move: a box holds it
        feed(run, pose, now)
        assert run.control(now).velocity != STOP
    feed(run, pose, 1.51)
    decision = run.control(1.51)
    assert decision.velocity == STOP and run.target is None
    assert run.map.states[1, 2] == OBSTACLE and 'stalled' in decision.events[0].text


def test_progress_of_a_few_centimetres_is_no_stall():
    run, pose = make_run()
    run.start()
    run.control(0.0)
    for step in range(1, 8):  # 4 cm every 0.5 s: slow, but moving
        feed(run, Pose2D(1.5 + 0.04 * step, 1.5, 0.0), 0.5 * step)
        assert run.control(0.5 * step).velocity != STOP, step
    assert run.target == (1, 2)


def test_a_cell_blocked_by_a_stall_is_cleared_only_after_many_free_views():
    cmap = CoverageMap(3, 3, 1.0, 0.0, 0.0, clear_after=3)
    cmap.states[:] = FREE
    cmap.mark_blocked((1, 2), free_views_to_clear=10)
    grid = np.zeros((30, 30), dtype=np.int8)  # all free around the robot in (1, 1)
    for view in range(9):
        cmap.fuse_grid(grid, 0.1, SEEN_ORIGIN, Pose2D(1.5, 1.5, 0.0))
        assert cmap.states[1, 2] == OBSTACLE, view
    cmap.fuse_grid(grid, 0.1, SEEN_ORIGIN, Pose2D(1.5, 1.5, 0.0))
    assert cmap.states[1, 2] == FREE


def test_the_status_is_never_complete_nor_at_full_ratio_while_a_frontier_remains():
    run = CoverageRun(CoverageMap(3, 3, 1.0, 0.0, 0.0), Always(RIGHT), 10, LIMITS)
    status = run.status()
    assert status['coverage_ratio'] == 0.0 and not status['complete']  # nothing known yet
    run.odometry(Pose2D(1.5, 1.5, 0.0), 0.0)  # start-up: one cell known, visited
    status = run.status()
    assert status['covered_cells'] == 1 and status['frontier_cells'] == 4
    assert status['coverage_ratio'] == pytest.approx(1 / 5) and not status['complete']
    run.map.states[:, :2] = VISITED  # mid-run: two columns covered, the third unknown
    status = run.status()
    assert status['frontier_cells'] == 3 and status['coverage_ratio'] == pytest.approx(6 / 9)
    assert not status['complete']
    run.map.states[:, 2] = OBSTACLE  # the end: the rest was seen to be obstacles
    status = run.status()
    assert status['complete'] and status['coverage_ratio'] == 1.0
    assert status['frontier_cells'] == 0


def test_a_huge_perception_grid_is_cropped_to_the_robot_neighbourhood():
    from ccpp_planner.runtime.coverage_map import crop_grid
    grid = np.zeros((5000, 5000), dtype=np.int8)
    cropped, origin = crop_grid(grid, 0.1, (-250.0, -250.0), 6.0)
    assert cropped.shape == (120, 120) and origin == pytest.approx((-6.0, -6.0))
    assert np.shares_memory(cropped, grid)
    empty, _ = crop_grid(grid, 0.1, (100.0, 100.0), 6.0)
    assert empty.size == 0


def test_a_partial_view_does_not_forgive_a_blocked_cell_the_free_views_it_still_needs():
    cmap = CoverageMap(3, 3, 1.0, 0.0, 0.0, clear_after=3)
    cmap.states[:] = FREE
    cmap.mark_blocked((1, 2), free_views_to_clear=10)
    sliver = np.full((30, 30), -1, dtype=np.int8)
    sliver[14:16, 20] = 0  # a 0.1 m strip of the blocked cell, seen free: too little to count
    cmap.fuse_grid(sliver, 0.1, SEEN_ORIGIN, Pose2D(1.5, 1.5, 0.0))
    grid = np.zeros((30, 30), dtype=np.int8)
    for view in range(9):
        cmap.fuse_grid(grid, 0.1, SEEN_ORIGIN, Pose2D(1.5, 1.5, 0.0))
        assert cmap.states[1, 2] == OBSTACLE, view
    cmap.fuse_grid(grid, 0.1, SEEN_ORIGIN, Pose2D(1.5, 1.5, 0.0))
    assert cmap.states[1, 2] == FREE


class Heeding(Always):
    """Always's move, noting each cell the run says the robot drives to."""

    def __init__(self, action: int) -> None:
        super().__init__(action)
        self.heading: list = []

    def heading_for(self, cell, worker=None):
        self.heading.append((cell, worker))


def test_the_policy_is_told_the_cell_of_each_move_as_it_is_chosen_the_safety_layers_included():
    # A policy that plans ahead plans the next decision while the robot drives this move.
    worker = object()  # the run only hands it on
    run = CoverageRun(CoverageMap(3, 3, 1.0, 0.0, 0.0), Heeding(UP), 10, LIMITS,
                      plan_worker=worker)
    run.map.states[:] = FREE
    run.map.states[0, 1] = OBSTACLE  # up is blocked: the safety layer picks the cell
    feed(run, Pose2D(1.5, 1.5, 0.0), 0.0, grid=False)
    run.start()
    run.control(0.0)
    assert run.policy.heading == [(run.target, worker)] and run.target != (0, 1)


class WorkerState:
    """What a PlanWorker says of itself (its process: test_plan_worker.py)."""

    def __init__(self) -> None:
        self.pid, self.deaths, self.restarting, self.failure = 41, 0, False, None


def test_each_death_of_the_plan_worker_is_one_warning_and_each_return_one_info_event():
    worker = WorkerState()
    run = CoverageRun(CoverageMap(3, 3, 1.0, 0.0, 0.0), Heeding(UP), 10, LIMITS,
                      plan_worker=worker)
    run.map.states[:] = FREE
    feed(run, Pose2D(1.5, 1.5, 0.0), 0.0, grid=False)
    run.start()

    def worker_events(now):
        return [(e.level, e.text) for e in run.control(now).events if 'plan worker' in e.text]
    assert worker_events(0.0) == []
    worker.pid, worker.deaths, worker.restarting = None, 1, True
    worker.failure = 'the plan worker process died (killed)'
    (level, text), = worker_events(0.05)
    assert level == 'warning' and 'died (killed)' in text and 'until it is restarted' in text
    assert worker_events(0.1) == []  # told once
    worker.pid, worker.restarting = 57, False
    (level, text), = worker_events(0.15)
    assert level == 'info' and 'back (pid 57, after 1 death)' in text
    assert worker_events(0.2) == []
    worker.pid, worker.deaths = None, 2  # and the restarts are spent
    (level, text), = worker_events(0.25)
    assert level == 'warning' and 'not restarted again' in text


class Failing(Always):
    """Always's move, except that the decisions numbered in `failing` raise (a planner bug)."""

    def __init__(self, action: int, failing=(), answer=None) -> None:
        super().__init__(action)
        self.failing, self.answer = set(failing), answer
        self.decisions = self.resets = 0

    def reset(self, known, robot, budget_left):
        self.resets += 1

    def act(self, known, robot, budget_left):
        self.decisions += 1
        if self.decisions in self.failing:
            raise RuntimeError('solver gave no tour')
        return self.action if self.answer is None else self.answer


def drive_to_target(run, now):
    """Put the robot in its target cell at `now`; return the control decision there."""
    x, y = run.map.centre_of(run.target)
    feed(run, Pose2D(x, y, 0.0), now)
    return run.control(now)


def test_a_planner_that_raises_is_replaced_for_that_move_reset_and_asked_again_next_move():
    # Known-tour's solver or a model can fail on a real map; the run must not die or stop.
    run = CoverageRun(CoverageMap(3, 3, 1.0, 0.0, 0.0), Failing(RIGHT, failing={2}), 10, LIMITS)
    run.map.states[:] = FREE
    feed(run, Pose2D(1.5, 1.5, 0.0), 0.0, grid=False)
    run.start()
    first = run.control(0.0)
    assert run.target == (1, 2) and first.events == []  # the planner's own move
    assert drive_to_target(run, 0.1).velocity == STOP and run.robot == (1, 2)
    second = run.control(0.2)  # the planner raises: the fallback moves, nothing stops
    errors = [e for e in second.events if e.level == 'error']
    assert len(errors) == 1 and 'RuntimeError: solver gave no tour' in errors[0].text
    assert 'Traceback' in errors[0].text  # the first failure brings its traceback
    assert run.state == RunState.COVERING and run.policy_failures == 1
    assert run.target is not None and run.map.states[run.target] == FREE
    assert second.velocity is not None
    assert run.counters.moves_made == 2
    drive_to_target(run, 0.3)
    run.control(0.4)  # the next decision resets the planner and takes its move again
    assert run.policy.resets == 2 and run.policy.decisions == 3
    assert run.policy_failures == 1


def test_a_move_that_is_none_of_the_four_counts_as_a_planner_failure():
    run = CoverageRun(CoverageMap(3, 3, 1.0, 0.0, 0.0), Failing(RIGHT, answer=7), 10, LIMITS)
    run.map.states[:] = FREE
    run.map.states[1, 1] = VISITED
    feed(run, Pose2D(1.5, 1.5, 0.0), 0.0, grid=False)
    run.start()
    decision = run.control(0.0)
    assert run.policy_failures == 1 and 'move 7 is not one of the 4 moves' in (
        decision.events[0].text)
    assert run.target is not None and abs(run.target[0] - 1) + abs(run.target[1] - 1) == 1
    second = [e for e in run.control(0.0).events if e.level == 'error']
    assert second == []  # a move in progress: no new decision, no new failure
