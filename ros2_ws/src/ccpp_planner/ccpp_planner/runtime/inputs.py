"""Validation of what planner_node receives, before anything uses it (ROS-free).

One rule for every input: an invalid message is dropped, counted under its reason, logged, and
never refreshes a watchdog. Each check returns None for a usable message, or a `Problem`: a short
reason that names the count in /diagnostics, and a detail for the log that says how to fix it.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple


class Problem(NamedTuple):
    """Why a message was dropped."""

    reason: str
    'Short and fixed (the key of its count), e.g. "grid: wrong frame".'
    detail: str
    'What was wrong with this message, for the log.'


@dataclass
class InputLimits:
    """What planner_node accepts."""

    base_frame: str = 'base_link'
    odom_frame: str = 'odom'
    max_grid_cells: int = 250_000
    max_stamp_skew: float = 1.0
    quaternion_tolerance: float = 0.01
    yaw_allowed: bool = False
    'Whether a grid may be rotated about z (map-frame inputs: the prior map, the keep-out mask).'


def _finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def stamp_problem(kind: str, stamp: float, now: float, limits: InputLimits) -> Optional[Problem]:
    """Return a Problem when `stamp` is more than `max_stamp_skew` from the node's clock."""
    if not math.isfinite(stamp) or abs(stamp - now) > limits.max_stamp_skew:
        return Problem(f'{kind}: stamp off the clock',
                       f'stamp {stamp:.3f} s is {stamp - now:+.3f} s from the node clock '
                       f'(limit {limits.max_stamp_skew} s): a clock out of sync, or a bag played '
                       'without --clock and use_sim_time')
    return None


def grid_problem(frame_id: str, width: int, height: int, resolution: float, data_length: int,
                 origin: Sequence[float], origin_orientation: Sequence[float], stamp: float,
                 now: float, limits: InputLimits, kind: str = 'grid') -> Optional[Problem]:
    """Check a perception OccupancyGrid's header and info against its data.

    `origin` is (x, y, z), `origin_orientation` the quaternion (x, y, z, w); the grid must be
    robot-centred in the base frame, unrotated, and no larger than `max_grid_cells`. `kind`
    names the input in the reasons ('grid', 'prior map').
    """
    if frame_id != limits.base_frame:
        return Problem(f'{kind}: wrong frame',
                       f"{kind} in frame '{frame_id}', expected "
                       f"'{limits.base_frame}' (robot-centred)")
    if width <= 0 or height <= 0:
        return Problem(f'{kind}: empty', f'{width} x {height} cells')
    if width * height > limits.max_grid_cells:
        return Problem(f'{kind}: too large',
                       f'{width} x {height} cells, more than '
                       f'max_grid_cells = {limits.max_grid_cells}')
    if data_length != width * height:
        return Problem(f'{kind}: data length',
                       f'{data_length} cells of data for {width} x '
                       f'{height} = {width * height}')
    if not math.isfinite(resolution) or resolution <= 0:
        return Problem(f'{kind}: resolution', f'resolution {resolution}: must be finite and > 0')
    if not _finite(origin) or not _finite(origin_orientation):
        return Problem(f'{kind}: origin',
                       f'origin {tuple(origin)} / {tuple(origin_orientation)} '
                       'is not finite')
    x, y, z, w = origin_orientation
    tolerance = limits.quaternion_tolerance
    if limits.yaw_allowed:
        if max(abs(x), abs(y)) > tolerance or abs(math.hypot(z, w) - 1.0) > tolerance:
            return Problem(f'{kind}: rotated',
                           f'origin orientation {tuple(origin_orientation)}: only a rotation '
                           'about z (a yaw) is read')
    elif abs(abs(w) - 1.0) > tolerance or max(abs(x), abs(y), abs(z)) > tolerance:
        return Problem(f'{kind}: rotated',
                       f'origin orientation {tuple(origin_orientation)}: only '
                       'unrotated grids (identity) are read')
    return stamp_problem(kind, stamp, now, limits)


def odometry_problem(frame_id: str, position: Sequence[float], orientation: Sequence[float],
                     linear: Sequence[float], angular: Sequence[float], stamp: float, now: float,
                     limits: InputLimits) -> Optional[Problem]:
    """Check an Odometry message: frame, finite values, a unit quaternion, its stamp."""
    if frame_id != limits.odom_frame:
        return Problem('odometry: wrong frame', f"odometry in frame '{frame_id}', expected "
                                                f"'{limits.odom_frame}'")
    if not _finite(position) or not _finite(linear) or not _finite(angular):
        return Problem('odometry: not finite', f'position {tuple(position)}, velocity '
                                               f'{tuple(linear)} / {tuple(angular)}')
    if not _finite(orientation):
        return Problem('odometry: quaternion', f'orientation {tuple(orientation)} is not finite')
    norm = math.sqrt(sum(v * v for v in orientation))
    if abs(norm - 1.0) > limits.quaternion_tolerance:
        return Problem('odometry: quaternion',
                       f'orientation {tuple(orientation)} has norm {norm:.4f}, not 1 '
                       f'(±{limits.quaternion_tolerance})')
    return stamp_problem('odometry', stamp, now, limits)


class Rejections:
    """Counts of dropped messages per reason, for /diagnostics."""

    def __init__(self) -> None:
        self.counts: Dict[str, int] = {}

    def add(self, problem: Problem) -> int:
        """Count one dropped message; return how many were dropped for its reason."""
        self.counts[problem.reason] = self.counts.get(problem.reason, 0) + 1
        return self.counts[problem.reason]

    @property
    def total(self) -> int:
        """Return how many messages were dropped in all."""
        return sum(self.counts.values())


def grid_yaw(origin_orientation: Sequence[float]) -> float:
    """Return the yaw (rad) of a grid origin's quaternion (x, y, z, w) rotated about z only."""
    _, _, z, w = origin_orientation
    return 2.0 * math.atan2(z, w)


class KeepoutZonesError(ValueError):
    """The keepout_zones parameter is not a list of polygons."""


def parse_keepout_zones(text: str) -> List[List[Tuple[float, float]]]:
    """Return the polygons of the keepout_zones parameter: YAML [[[x, y], ...], ...] in metres.

    An empty string is no zone. Anything else that is not a list of polygons of three or more
    finite [x, y] points raises KeepoutZonesError, naming what is wrong.
    """
    if not text.strip():
        return []
    import yaml
    try:
        zones = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise KeepoutZonesError(f'keepout_zones is not YAML: {error}') from error
    if not isinstance(zones, list):
        raise KeepoutZonesError(f'keepout_zones must be a list of polygons, got {zones!r}')
    polygons = []
    for number, zone in enumerate(zones):
        try:
            points = [(float(p[0]), float(p[1])) for p in zone if len(p) == 2]
        except (TypeError, ValueError, IndexError):
            points = []
        if not isinstance(zone, list) or len(points) != len(zone) or len(points) < 3 or not all(
                math.isfinite(v) for point in points for v in point):
            raise KeepoutZonesError(f'keepout_zones polygon {number}: {zone!r} is not three or '
                                    'more finite [x, y] points')
        polygons.append(points)
    return polygons
