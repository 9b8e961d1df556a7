"""The departures measurement of scripts/tie_study.py (docs/benchmark.md §1b), as a specification.

The teacher's cost-to-go on the true map makes the student's extra moves add up exactly: by the
performance difference lemma, the regrets of the student's departures from its teacher sum to
its moves less the teacher's own, game by game. A measurement that broke this would be wrong.
"""

import numpy as np

from ccpp_planner.game.maps import parse_map_spec


def test_regrets_of_the_departures_add_up_to_the_students_extra_moves(study_script):
    study = study_script('tie_study')
    episode = next(iter(parse_map_spec('garden:1:3:24')))
    game = study.departures_game(('', 'warnsdorff-learned', episode))
    assert game['regrets'], 'the student never departed: the check would hold trivially'
    assert sum(game['regrets']) == game['moves'] - game['teacher_moves']


def test_regret_labels_make_the_better_of_the_two_moves_best(study_script):
    study = study_script('tie_study')
    episode = next(iter(parse_map_spec('garden:1:3:24')))
    planes, features, regret, imitate, regrets = study.regret_share(
        ('', 'warnsdorff-learned', [episode]))
    assert len(planes) == len(features) == len(regret) == len(imitate) == len(regrets) > 0
    for scores, own, cost in zip(regret, imitate, regrets):
        teacher_move = int(np.nanargmax(own))
        scored = np.flatnonzero(scores > -1e4)  # the student's move and the teacher's
        assert teacher_move in scored and len(scored) == 2
        student_move = int(scored[scored != teacher_move][0])
        best = set(np.flatnonzero(scores == np.nanmax(scores)).tolist())
        if cost < 0:
            assert best == {student_move}
        elif cost > 0:
            assert best == {teacher_move}
        else:
            assert best == {student_move, teacher_move}
