"""A minimal robot world for planner_node tests: unicycle odometry and a perfect grid sensor.

`GridWorld` integrates each cmd_vel Twist for one control period into /odom and publishes the
robot-centred perception grid (base_link, 0.1 m cells) of a known cell world, as the perception
node would. With `lag` > 0 both reach the node that long after they were measured: stamped then,
and showing the robot where it was then, as from a slow link or a sensor pipeline that falls
behind. `odometry_lag`, when set, delays odometry alone (an odometry filter slower than the
camera pipeline): a grid then arrives before the odometry of its stamp. Plain rclpy publishers
and subscriptions on the test's own context.
"""

import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
from rclpy.qos import QoSProfile


class GridWorld:
    """Obstacle cells of `cell_size` metres from the odom origin; the robot starts at `start`."""

    def __init__(self, ros, obstacles: np.ndarray, start, cell_size: float = 0.5,
                 control_rate: float = 50.0, sensor_range: float = 1.3) -> None:
        self.ros = ros
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.cell_size = cell_size
        self.dt = 1.0 / control_rate
        # The axes of ccpp_planner.game.grid: row 0 is the +y edge of the world.
        self.rows = self.obstacles.shape[0]
        self.x = (start[1] + 0.5) * cell_size
        self.y = (self.rows - start[0] - 0.5) * cell_size
        self.yaw = 0.0
        self.node = ros.node('grid_world')
        self.odom_publisher = self.node.create_publisher(Odometry, '/odom', 50)
        self.grid_publisher = self.node.create_publisher(OccupancyGrid,
                                                         'perception/occupancy_grid',
                                                         QoSProfile(depth=5))
        self.commands = []
        self.node.create_subscription(Twist, 'cmd_vel', self.on_twist, 50)
        self.publishing_odometry = True
        self.publishing_grids = True
        self.sensor_cells = int(round(2 * sensor_range / 0.1))
        self.cells_entered = set()
        self.lag = 0.0
        self.odometry_lag = None  # None: odometry lags as the grids do
        self.odometry_sent = -math.inf  # the stamp of the last odometry published
        self.measured = []  # (stamp in s, stamp message, x, y, yaw), newest last

    def robot_cell(self):
        return (self.rows - 1 - math.floor(self.y / self.cell_size),
                math.floor(self.x / self.cell_size))

    def on_twist(self, twist: Twist) -> None:
        self.commands.append((twist.linear.x, twist.angular.z))
        self.yaw += twist.angular.z * self.dt
        self.x += twist.linear.x * math.cos(self.yaw) * self.dt
        self.y += twist.linear.x * math.sin(self.yaw) * self.dt
        self.cells_entered.add(self.robot_cell())

    def publish(self) -> None:
        """Publish odometry and a perception grid at the poses measured their lags ago.

        Every measurement's odometry is published, in order (an odometry stream that lags but
        drops nothing); a grid for the newest due measurement only (a camera pipeline that falls
        behind skips frames).
        """
        now = self.node.get_clock().now()
        self.measured.append((now.nanoseconds * 1e-9, now.to_msg(), self.x, self.y, self.yaw))
        newest = self.measured[-1][0]
        odometry_lag = self.lag if self.odometry_lag is None else self.odometry_lag
        odometry_due = [m for m in self.measured
                        if self.odometry_sent < m[0] <= newest - odometry_lag]
        for _, stamp, x, y, yaw in odometry_due if self.publishing_odometry else ():
            self.odom_publisher.publish(self.odometry(stamp, x, y, yaw))
        if odometry_due:
            self.odometry_sent = odometry_due[-1][0]
        grid_due = [m for m in self.measured if m[0] <= newest - self.lag]
        if self.publishing_grids and grid_due:
            _, stamp, x, y, yaw = grid_due[-1]
            self.grid_publisher.publish(self.sensor_grid(stamp, x, y, yaw))
        # Keep the newest grid measurement due and every odometry measurement not yet sent.
        self.measured = [m for m in self.measured if m[0] > self.odometry_sent
                         or (grid_due and m[0] >= grid_due[-1][0])]

    def odometry(self, stamp, x=None, y=None, yaw=None) -> Odometry:
        """Return the odometry of (x, y, yaw), the current pose by default, stamped `stamp`."""
        x = self.x if x is None else x
        y = self.y if y is None else y
        yaw = self.yaw if yaw is None else yaw
        odometry = Odometry()
        odometry.header.stamp, odometry.header.frame_id = stamp, 'odom'
        odometry.child_frame_id = 'base_link'
        odometry.pose.pose.position.x, odometry.pose.pose.position.y = x, y
        odometry.pose.pose.orientation.z = math.sin(yaw / 2)
        odometry.pose.pose.orientation.w = math.cos(yaw / 2)
        return odometry

    def sensor_grid(self, stamp, x=None, y=None, yaw=None) -> OccupancyGrid:
        """Return the perception grid seen from (x, y, yaw), the current pose by default."""
        x = self.x if x is None else x
        y = self.y if y is None else y
        yaw = self.yaw if yaw is None else yaw
        n, resolution = self.sensor_cells, 0.1
        half = n * resolution / 2
        local = (np.arange(n) + 0.5) * resolution - half
        lx, ly = np.meshgrid(local, local)
        c, s = math.cos(yaw), math.sin(yaw)
        wx, wy = x + c * lx - s * ly, y + s * lx + c * ly
        cols = np.floor(wx / self.cell_size).astype(int)
        rows = self.rows - 1 - np.floor(wy / self.cell_size).astype(int)
        rows_n, cols_n = self.obstacles.shape
        inside = (rows >= 0) & (rows < rows_n) & (cols >= 0) & (cols < cols_n)
        data = np.full((n, n), -1, dtype=np.int8)
        data[inside] = np.where(self.obstacles[rows[inside], cols[inside]], 100, 0)
        grid = OccupancyGrid()
        grid.header.stamp, grid.header.frame_id = stamp, 'base_link'
        grid.info.resolution, grid.info.width, grid.info.height = resolution, n, n
        grid.info.origin.position.x = grid.info.origin.position.y = -half
        grid.info.origin.orientation.w = 1.0
        grid.data = data.ravel().tolist()
        return grid
