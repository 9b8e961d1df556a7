"""Maps for the coverage game: the thesis distribution, garden maps and ROS map_server maps.

A map is a bool grid of robot-sized cells (True = obstacle), row 0 at the top. An `Episode` adds
the start cell and the movement budget, so that every policy of a benchmark plays the same games.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, List, Optional, Tuple

import numpy as np
import yaml

from ccpp_planner.game.coverage_game import reachable_cells


@dataclass
class Episode:
    """One game to play: a map, a start cell and a movement budget."""

    map_id: str
    obstacles: np.ndarray
    start: Tuple[int, int]
    budget: int
    unknown: Optional[np.ndarray] = field(default=None, repr=False)
    'Cells the source map did not know (map_server maps); they are obstacles in the game.'

    @property
    def reachable(self) -> np.ndarray:
        """Return the free cells 4-connected to the start."""
        return reachable_cells(self.obstacles, self.start)


def random_free_start(obstacles: np.ndarray, rng: np.random.Generator,
                      largest_area: bool = False) -> Tuple[int, int]:
    """Pick a random free cell; with `largest_area`, one in the largest connected free area."""
    from scipy import ndimage
    free = ~obstacles
    if largest_area:
        labels, count = ndimage.label(free)
        if count == 0:
            raise ValueError('map has no free cell')
        sizes = np.bincount(labels.ravel())[1:]
        free = labels == 1 + int(np.argmax(sizes))
    cells = np.argwhere(free)
    if len(cells) == 0:
        raise ValueError('map has no free cell')
    row, col = cells[rng.integers(len(cells))]
    return int(row), int(col)


def thesis_map(rng: np.random.Generator, size: int = 10, obstacle_count: Tuple[int, int] = (2, 3),
               obstacle_side: Tuple[int, int] = (1, 3)) -> np.ndarray:
    """Draw a thesis map: `size` x `size`, 2-3 rectangles with sides uniform in `obstacle_side`."""
    obstacles = np.zeros((size, size), dtype=bool)
    for _ in range(rng.integers(obstacle_count[0], obstacle_count[1] + 1)):
        height, width = rng.integers(obstacle_side[0], obstacle_side[1] + 1, size=2)
        row = rng.integers(0, size - height + 1)
        col = rng.integers(0, size - width + 1)
        obstacles[row:row + height, col:col + width] = True
    return obstacles


def thesis_episodes(count: int, seed: int, size: int = 10,
                    budget: Tuple[int, int] = (80, 150)) -> List[Episode]:
    """Return `count` thesis games: map, random start, budget uniform in `budget` (inclusive)."""
    rng = np.random.default_rng(seed)
    episodes = []
    for index in range(count):
        obstacles = thesis_map(rng, size)
        start = random_free_start(obstacles, rng)
        episodes.append(Episode(f'thesis-{seed}-{index}', obstacles, start,
                                int(rng.integers(budget[0], budget[1] + 1))))
    return episodes


def garden_map(rng: np.random.Generator, size: int = 32) -> np.ndarray:
    """Draw a garden: an L-shaped or rectangular lawn with walls, flower beds and trees."""
    obstacles = np.zeros((size, size), dtype=bool)
    if rng.random() < 0.5:  # L-shaped border: a corner of the square is not lawn
        height, width = rng.integers(size // 4, size // 2 + 1, size=2)
        rows = slice(0, height) if rng.random() < 0.5 else slice(size - height, size)
        cols = slice(0, width) if rng.random() < 0.5 else slice(size - width, size)
        obstacles[rows, cols] = True
    for _ in range(rng.integers(1, 3)):  # walls: straight, one cell thick
        length = rng.integers(size // 5, size // 2)
        row, col = rng.integers(0, size, size=2)
        if rng.random() < 0.5:
            obstacles[row, col:col + length] = True
        else:
            obstacles[row:row + length, col] = True
    for _ in range(rng.integers(2, 5)):  # flower beds
        height, width = rng.integers(2, max(3, size // 6) + 1, size=2)
        row, col = rng.integers(0, size - height), rng.integers(0, size - width)
        obstacles[row:row + height, col:col + width] = True
    for _ in range(rng.integers(size // 4, size // 2)):  # trees: one cell or two by two
        side = 1 if rng.random() < 0.7 else 2
        row, col = rng.integers(0, size - side + 1, size=2)
        obstacles[row:row + side, col:col + side] = True
    return obstacles


def garden_episodes(count: int, seed: int, size: int = 32,
                    budget_factor: float = 1.5) -> List[Episode]:
    """Return garden games: start in the largest lawn area, budget = factor x reachable."""
    rng = np.random.default_rng(seed)
    episodes = []
    for index in range(count):
        obstacles = garden_map(rng, size)
        start = random_free_start(obstacles, rng, largest_area=True)
        reachable = int(reachable_cells(obstacles, start).sum())
        episodes.append(Episode(f'garden{size}-{seed}-{index}', obstacles, start,
                                int(round(budget_factor * reachable))))
    return episodes


@dataclass
class OccupancyImage:
    """A map_server map: per-pixel occupancy (1 occupied, 0 free, -1 unknown) and geometry."""

    occupancy: np.ndarray
    resolution: float
    origin: Tuple[float, float, float]


def load_map_server_map(yaml_path: Path) -> OccupancyImage:
    """Read a ROS map_server map (YAML + PGM/PNG) in trinary mode, honouring negate and thresholds.

    As map_server does: p = (255 - v) / 255 (or v / 255 with negate); occupied where
    p > occupied_thresh, free where p < free_thresh, unknown between.
    """
    from PIL import Image
    yaml_path = Path(yaml_path)
    try:
        spec = yaml.safe_load(yaml_path.read_text())
        image_path = yaml_path.parent / spec['image']
        resolution = float(spec['resolution'])
        occupied_thresh = float(spec.get('occupied_thresh', 0.65))
        free_thresh = float(spec.get('free_thresh', 0.25))
        negate = bool(int(spec.get('negate', 0)))
        origin = tuple(float(v) for v in spec.get('origin', (0.0, 0.0, 0.0)))
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise ValueError(f'{yaml_path}: not a map_server map YAML ({error})') from error
    mode = spec.get('mode', 'trinary')
    if mode != 'trinary':
        raise ValueError(f'{yaml_path}: mode {mode!r} is not supported (only trinary)')
    if resolution <= 0:
        raise ValueError(f'{yaml_path}: resolution must be > 0')
    with Image.open(image_path) as image:
        # map_server averages the colour channels; alpha is ignored in trinary mode.
        pixels = np.asarray(image.convert('RGB'), dtype=np.float64).mean(axis=2)
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    occupancy = np.full(p.shape, -1, dtype=np.int8)
    occupancy[p > occupied_thresh] = 1
    occupancy[p < free_thresh] = 0
    x, y, yaw = (list(origin) + [0.0, 0.0, 0.0])[:3]  # map_server's origin: x, y, yaw
    return OccupancyImage(occupancy, resolution, (x, y, yaw))


def resample_to_cells(image: OccupancyImage, cell_size: float) -> Tuple[np.ndarray, np.ndarray]:
    """Resample a map to `cell_size` cells: (obstacles, unknown) bool grids, row 0 on top.

    A cell is an obstacle if any part of it is occupied, unknown if any part is unknown and none
    occupied, free otherwise. Partial cells at the bottom and right edges keep the pixels they
    have.
    """
    if cell_size < image.resolution:
        raise ValueError(f'cell size {cell_size} m is finer than the map resolution '
                         f'{image.resolution} m')
    height, width = image.occupancy.shape
    cell_rows = (np.arange(height) * image.resolution / cell_size + 1e-9).astype(np.int64)
    cell_cols = (np.arange(width) * image.resolution / cell_size + 1e-9).astype(np.int64)
    shape = (cell_rows[-1] + 1, cell_cols[-1] + 1)
    index = (cell_rows[:, None] * shape[1] + cell_cols[None, :]).ravel()
    occupied = np.bincount(index, (image.occupancy == 1).ravel(), shape[0] * shape[1]) > 0
    unknown = np.bincount(index, (image.occupancy == -1).ravel(), shape[0] * shape[1]) > 0
    occupied = occupied.reshape(shape)
    unknown = unknown.reshape(shape) & ~occupied
    return occupied, unknown


def load_scenarios(path: Path, cell_size: float) -> List[Episode]:
    """Read a scenario file: a YAML list of {map, start: [row, col], budget} (paths relative)."""
    path = Path(path)
    entries = yaml.safe_load(path.read_text())
    if not isinstance(entries, list):
        raise ValueError(f'{path}: expected a list of {{map, start, budget}} entries')
    episodes = []
    cache = {}
    for number, entry in enumerate(entries):
        try:
            map_path = (path.parent / entry['map']).resolve()
            start = (int(entry['start'][0]), int(entry['start'][1]))
            budget = int(entry['budget'])
        except (KeyError, TypeError, ValueError, IndexError) as error:
            raise ValueError(f'{path}: entry {number} needs map, start: [row, col] and budget '
                             f'({error})') from error
        if map_path not in cache:
            cache[map_path] = resample_to_cells(load_map_server_map(map_path), cell_size)
        obstacles, unknown = cache[map_path]
        blocked = obstacles | unknown
        rows, cols = blocked.shape
        if not (0 <= start[0] < rows and 0 <= start[1] < cols):
            raise ValueError(f'{path}: entry {number}: start {start} outside the '
                             f'{rows}x{cols} grid')
        if blocked[start]:
            raise ValueError(f'{path}: entry {number}: start {start} is not a free cell')
        name = entry.get('name', f'{map_path.stem}-{number}')
        episodes.append(Episode(name, blocked, start, budget, unknown=unknown))
    return episodes


def parse_map_spec(spec: str) -> Iterator[Episode]:
    """Expand a `--maps` spec: thesis:COUNT:SEED[:SIZE] or garden:COUNT:SEED[:SIZE]."""
    parts = spec.split(':')
    try:
        kind, count, seed = parts[0], int(parts[1]), int(parts[2])
        size = int(parts[3]) if len(parts) > 3 else None
    except (IndexError, ValueError) as error:
        raise ValueError(f'map spec {spec!r}: expected KIND:COUNT:SEED[:SIZE]') from error
    if kind == 'thesis':
        return iter(thesis_episodes(count, seed, size or 10))
    if kind == 'garden':
        return iter(garden_episodes(count, seed, size or 32))
    raise ValueError(f'map spec {spec!r}: unknown kind {kind!r} (thesis, garden)')
