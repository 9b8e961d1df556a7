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
    return generated_episodes('garden', count, seed, size, budget_factor)


def inside_polygon(vertices: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Return which cell centres of a rows x cols grid lie inside `vertices` ((N, 2) row, col).

    The even-odd crossing rule, vectorised over the cells: a few lines of numpy instead of a
    drawing library in a robot package.
    """
    r, c = np.mgrid[0:rows, 0:cols] + 0.5
    inside = np.zeros((rows, cols), dtype=bool)
    for (r0, c0), (r1, c1) in zip(vertices, np.roll(vertices, -1, axis=0)):
        if r0 == r1:
            continue
        crosses = (r0 <= r) != (r1 <= r)
        at = c0 + (r - r0) * (c1 - c0) / (r1 - r0)
        inside ^= crosses & (c < at)
    return inside


def random_polygon(rng: np.random.Generator, centre: Tuple[float, float], radius: float,
                   corners: int, roughness: float) -> np.ndarray:
    """Return a star-shaped polygon: `corners` vertices at radii radius x (1 ± roughness).

    The vertices lie at evenly spaced angles, each jittered by up to a third of the spacing.
    """
    spacing = 2 * np.pi / corners
    angles = (rng.uniform(0, spacing) + spacing * np.arange(corners)
              + rng.uniform(-spacing / 3, spacing / 3, corners))
    radii = radius * (1 + roughness * rng.uniform(-1, 1, corners))
    return np.stack([centre[0] + radii * np.sin(angles), centre[1] + radii * np.cos(angles)], 1)


def field_map(rng: np.random.Generator, size: int = 48) -> np.ndarray:
    """Draw a field: a rough polygon of lawn with holes (ponds, tree islands, sheds) and trees."""
    half = size / 2
    outline = random_polygon(rng, (half, half), 0.42 * size, int(rng.integers(5, 10)), 0.25)
    obstacles = ~inside_polygon(outline, size, size)
    for _ in range(rng.integers(1, 4)):  # holes: polygons well inside the field
        centre = tuple(rng.uniform(0.3 * size, 0.7 * size, 2))
        hole = random_polygon(rng, centre, rng.uniform(0.04, 0.1) * size,
                              int(rng.integers(3, 7)), 0.4)
        obstacles |= inside_polygon(hole, size, size)
    for _ in range(rng.integers(size // 8, size // 4)):  # single trees
        row, col = rng.integers(0, size, size=2)
        obstacles[row, col] = True
    return obstacles


def rooms_map(rng: np.random.Generator, size: int = 40, depth: int = 4,
              smallest: int = 10) -> np.ndarray:
    """Draw rooms and corridors: walls that split the floor recursively, with doors, and furniture.

    Each split leaves a door one to three cells wide; a split along a long side may leave a
    corridor (two walls with a gap between them). A room is split `depth` times at most, and not
    once its longer side is below `smallest` (at least 9) cells.
    """
    if smallest < 9:  # a split keeps 4 cells on either side of its wall
        raise ValueError(f'rooms_map: smallest {smallest} is below 9 cells')
    obstacles = np.zeros((size, size), dtype=bool)

    def split(top: int, left: int, bottom: int, right: int, depth: int) -> None:
        height, width = bottom - top, right - left
        if depth == 0 or max(height, width) < smallest or min(height, width) < 4:
            if height > 4 and width > 4 and rng.random() < 0.7:  # a piece of furniture
                h = rng.integers(1, max(2, height // 3) + 1)
                w = rng.integers(1, max(2, width // 3) + 1)
                row, col = rng.integers(top + 1, bottom - h), rng.integers(left + 1, right - w)
                obstacles[row:row + h, col:col + w] = True
            return
        corridor = 2 if max(height, width) >= 14 and rng.random() < 0.3 else 0
        if height >= width:
            at = int(rng.integers(top + 4, bottom - 4 - corridor))
            for wall in {at, at + corridor + 1} if corridor else {at}:
                obstacles[wall, left:right] = True
                door = int(rng.integers(left, right - 3))
                obstacles[wall, door:door + int(rng.integers(1, 4))] = False
            split(top, left, at, right, depth - 1)
            split(at + 1 + (corridor + 1 if corridor else 0), left, bottom, right, depth - 1)
        else:
            at = int(rng.integers(left + 4, right - 4 - corridor))
            for wall in {at, at + corridor + 1} if corridor else {at}:
                obstacles[top:bottom, wall] = True
                door = int(rng.integers(top, bottom - 3))
                obstacles[door:door + int(rng.integers(1, 4)), wall] = False
            split(top, left, bottom, at, depth - 1)
            split(top, at + 1 + (corridor + 1 if corridor else 0), bottom, right, depth - 1)

    split(0, 0, size, size, depth)
    return obstacles


def indoor_map(rng: np.random.Generator, size: int = 48) -> np.ndarray:
    """Draw the SLAM map of a building floor: small rooms on a ragged footprint, cluttered.

    What the clean `rooms_map` lacks and a real floor scanned by a robot has: rooms of two to
    four and a half metres (at 0.5 m cells), a footprint that is not the square, shelves and
    boxes against the walls that close doors and leave one-cell dead ends, free-standing
    pillars, and wall cells the scan saw through (narrow gaps). Only the largest area is played.
    """
    from scipy import ndimage
    obstacles = rooms_map(rng, size, depth=6, smallest=9)
    for _ in range(rng.integers(1, 4)):  # the footprint: notches cut from the outline
        height, width = rng.integers(size // 6, size // 3 + 1, size=2)
        rows = slice(0, height) if rng.random() < 0.5 else slice(size - height, size)
        cols = slice(0, width) if rng.random() < 0.5 else slice(size - width, size)
        obstacles[rows, cols] = True
    obstacles[[0, -1], :] = True
    obstacles[:, [0, -1]] = True
    for _ in range(rng.integers(size * size // 30, size * size // 15)):  # clutter at the walls
        cells = np.argwhere(~obstacles & ndimage.binary_dilation(obstacles))
        row, col = cells[rng.integers(len(cells))]
        length = int(rng.integers(1, 3))
        height, width = (1, length) if rng.random() < 0.5 else (length, 1)
        obstacles[row:row + height, col:col + width] = True
    for _ in range(rng.integers(size // 8, size // 4)):  # pillars and boxes in the open
        row, col = rng.integers(1, size - 1, size=2)
        obstacles[row, col] = True
    walls = np.argwhere(obstacles[1:-1, 1:-1]) + 1  # scan noise: wall cells seen through
    for row, col in walls[rng.choice(len(walls), size=max(1, len(walls) // 80), replace=False)]:
        obstacles[row, col] = False
    return obstacles


GENERATORS = {'garden': (garden_map, 32), 'field': (field_map, 48), 'rooms': (rooms_map, 40),
              'indoor': (indoor_map, 48)}
'Robot-scale map families of `--maps`: kind -> (generator, default side).'


def generated_episodes(kind: str, count: int, seed: int, size: Optional[int] = None,
                       budget_factor: float = 1.5) -> List[Episode]:
    """Return games of family `kind`: start in the largest area, budget = factor x reachable."""
    generator, default = GENERATORS[kind]
    size = size or default
    rng = np.random.default_rng(seed)
    episodes = []
    for index in range(count):
        obstacles = generator(rng, size)
        start = random_free_start(obstacles, rng, largest_area=True)
        reachable = int(reachable_cells(obstacles, start).sum())
        episodes.append(Episode(f'{kind}{size}-{seed}-{index}', obstacles, start,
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
    """Expand a `--maps` spec: KIND:COUNT:SEED[:SIZE], KIND thesis or one of GENERATORS."""
    parts = spec.split(':')
    try:
        kind, count, seed = parts[0], int(parts[1]), int(parts[2])
        size = int(parts[3]) if len(parts) > 3 else None
    except (IndexError, ValueError) as error:
        raise ValueError(f'map spec {spec!r}: expected KIND:COUNT:SEED[:SIZE]') from error
    if kind == 'thesis':
        return iter(thesis_episodes(count, seed, size or 10))
    if kind in GENERATORS:
        return iter(generated_episodes(kind, count, seed, size))
    raise ValueError(f'map spec {spec!r}: unknown kind {kind!r} '
                     f'(thesis, {", ".join(GENERATORS)})')
