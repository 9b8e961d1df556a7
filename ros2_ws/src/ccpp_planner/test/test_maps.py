"""Map sources: thesis distribution, gardens, map_server maps resampled to robot-sized cells."""

from pathlib import Path

import numpy as np
from PIL import Image
import pytest

from ccpp_planner.game.maps import (garden_episodes, load_map_server_map, load_scenarios,
                                    parse_map_spec, resample_to_cells, thesis_episodes)

PACKAGE = Path(__file__).resolve().parents[1]


def write_map(tmp_path, pixels, negate=0, occupied=0.65, free=0.196, resolution=0.1):
    Image.fromarray(np.array(pixels, dtype=np.uint8)).save(tmp_path / 'map.pgm')
    (tmp_path / 'map.yaml').write_text(
        f'image: map.pgm\nresolution: {resolution}\norigin: [0.0, 0.0, 0.0]\n'
        f'negate: {negate}\noccupied_thresh: {occupied}\nfree_thresh: {free}\n')
    return tmp_path / 'map.yaml'


def test_map_server_trinary_thresholds_give_free_occupied_and_unknown(tmp_path):
    # 254 free, 0 occupied, 205 unknown, as map_server saves them.
    image = load_map_server_map(write_map(tmp_path, [[254, 0, 205]]))
    assert image.occupancy.tolist() == [[0, 1, -1]]
    assert image.resolution == pytest.approx(0.1)


def test_map_server_negate_inverts_the_image(tmp_path):
    # With negate, p = v / 255: 254 is occupied, 0 free, 100 (p = 0.39) unknown.
    image = load_map_server_map(write_map(tmp_path, [[254, 0, 100]], negate=1))
    assert image.occupancy.tolist() == [[1, 0, -1]]


def test_a_cell_is_an_obstacle_if_any_part_of_it_is(tmp_path):
    pixels = np.full((4, 4), 254)
    pixels[0, 0] = 0      # one occupied pixel in the top-left 0.2 m cell
    pixels[3, 3] = 205    # one unknown pixel in the bottom-right cell
    obstacles, unknown = resample_to_cells(load_map_server_map(write_map(tmp_path, pixels)), 0.2)
    assert obstacles.tolist() == [[True, False], [False, False]]
    assert unknown.tolist() == [[False, False], [False, True]]


def test_resampling_keeps_partial_edge_cells_and_rejects_finer_cells(tmp_path):
    image = load_map_server_map(write_map(tmp_path, np.full((5, 3), 254)))
    obstacles, _ = resample_to_cells(image, 0.2)
    assert obstacles.shape == (3, 2)
    with pytest.raises(ValueError, match='finer'):
        resample_to_cells(image, 0.05)


def test_basement_resamples_to_60_by_60_cells_with_a_large_free_area():
    image = load_map_server_map(PACKAGE / 'maps' / 'basement' / 'basement.yaml')
    obstacles, unknown = resample_to_cells(image, 0.5)
    assert obstacles.shape == (60, 60)
    assert (~obstacles & ~unknown).sum() > 800


def test_scenario_paths_are_relative_and_bad_entries_are_named(tmp_path):
    write_map(tmp_path, np.full((10, 10), 254))
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text('- map: map.yaml\n  start: [1, 2]\n  budget: 30\n')
    (episode,) = load_scenarios(scenario, 0.2)
    assert episode.obstacles.shape == (5, 5) and episode.start == (1, 2) and episode.budget == 30
    scenario.write_text('- map: map.yaml\n  start: [9, 9]\n  budget: 30\n')
    with pytest.raises(ValueError, match='outside'):
        load_scenarios(scenario, 0.2)
    scenario.write_text('- map: map.yaml\n  budget: 30\n')
    with pytest.raises(ValueError, match='entry 0 needs'):
        load_scenarios(scenario, 0.2)


def test_thesis_episodes_follow_the_thesis_distribution_and_are_seeded():
    episodes = thesis_episodes(200, seed=5)
    assert all(e.obstacles.shape == (10, 10) for e in episodes)
    assert all(80 <= e.budget <= 150 for e in episodes)
    assert all(not e.obstacles[e.start] for e in episodes)
    assert all(1 <= e.obstacles.sum() <= 27 for e in episodes)  # rectangles may overlap
    assert np.mean([e.obstacles.sum() for e in episodes]) > 5
    again = thesis_episodes(200, seed=5)
    assert all((a.obstacles == b.obstacles).all() and a.start == b.start
               for a, b in zip(episodes, again))


def test_garden_budget_is_one_and_a_half_times_the_reachable_cells():
    for episode in garden_episodes(5, seed=1, size=32):
        assert episode.obstacles.shape == (32, 32)
        assert episode.budget == round(1.5 * episode.reachable.sum())


def test_map_spec_errors_say_what_is_expected():
    assert len(list(parse_map_spec('garden:2:0:64'))) == 2
    with pytest.raises(ValueError, match='KIND:COUNT:SEED'):
        parse_map_spec('thesis:ten')
    with pytest.raises(ValueError, match='unknown kind'):
        parse_map_spec('maze:3:1')


@pytest.mark.parametrize('kind,size', [('field', 48), ('rooms', 40), ('field', 16), ('rooms', 64)])
def test_robot_scale_families_are_seeded_and_start_in_their_largest_area(kind, size):
    from ccpp_planner.game.maps import generated_episodes
    episodes = generated_episodes(kind, 8, seed=4, size=size)
    again = generated_episodes(kind, 8, seed=4, size=size)
    for episode, same in zip(episodes, again):
        assert episode.obstacles.shape == (size, size)
        assert (episode.obstacles == same.obstacles).all() and episode.start == same.start
        assert episode.reachable.sum() >= 0.25 * size * size, episode.map_id
        assert episode.budget == round(1.5 * episode.reachable.sum())
    assert len({episode.obstacles.tobytes() for episode in episodes}) == 8


def test_indoor_floors_are_seeded_walled_and_have_the_dead_ends_clean_rooms_lack():
    from ccpp_planner.game.maps import generated_episodes

    def dead_ends(episode):  # reachable cells with one reachable neighbour
        area = np.pad(episode.reachable, 1)
        around = (area[:-2, 1:-1].astype(int) + area[2:, 1:-1] + area[1:-1, :-2]
                  + area[1:-1, 2:])
        return int((episode.reachable & (around == 1)).sum())

    floors = generated_episodes('indoor', 8, seed=4, size=48)
    for floor, same in zip(floors, generated_episodes('indoor', 8, seed=4, size=48)):
        assert (floor.obstacles == same.obstacles).all() and floor.start == same.start
        assert floor.obstacles[[0, -1]].all() and floor.obstacles[:, [0, -1]].all(), floor.map_id
        assert floor.reachable.sum() >= 0.1 * 48 * 48, floor.map_id
    rooms = generated_episodes('rooms', 8, seed=4, size=48)
    assert sum(map(dead_ends, floors)) > 8 + sum(map(dead_ends, rooms))


def test_rooms_smaller_than_a_split_needs_are_refused_by_name():
    from ccpp_planner.game.maps import rooms_map
    with pytest.raises(ValueError, match='smallest 8 is below 9'):
        rooms_map(np.random.default_rng(0), 40, smallest=8)


def test_an_unknown_map_kind_names_every_kind():
    with pytest.raises(ValueError, match='thesis, garden, field, rooms'):
        list(parse_map_spec('forest:3:1'))
