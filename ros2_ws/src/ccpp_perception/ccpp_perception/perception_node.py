"""perception_node: ZED point cloud in, robot-centred occupancy grid (base_link) out.

Subscribes to the ZED wrapper's registered cloud with best-effort QoS (which matches best-effort
and reliable publishers), takes the raw CDR bytes and reads them in place with
ccpp_perception.cloud_cdr (rclpy's deserialisation of a 14.7 MB cloud is several times slower, and
rosbags' copies the points), runs ObstacleGridPipeline and publishes a
nav_msgs/OccupancyGrid stamped with the cloud's stamp. Where the cloud has colour, its ground is
classed as lawn or not (ccpp_perception.lawn) and published as a second grid, and the points of
each class optionally as clouds. Clouds it cannot use are dropped with a throttled warning that
says why; the node keeps running.
"""

from collections import deque
from dataclasses import replace
import math
import time
from typing import Deque, Dict, List, Optional, Set

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import OccupancyGrid
import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from ccpp_common.lifecycle import ManagedNode
from ccpp_common.node_main import run_node
from ccpp_common.ros_parameters import apply_parameter_changes, declare_parameters
from ccpp_perception.cloud_cdr import read_point_cloud
from ccpp_perception.cloud_fields import CloudRejected, rgb_view, xyz_view
from ccpp_perception.lawn import classify_lawn, LAWN, LawnConfig, NOT_LAWN
from ccpp_perception.messages import occupancy_grid, xyz_cloud
from ccpp_perception.parameters import PerceptionParameters
from ccpp_perception.pipeline import (CameraMount, check_mount, GridResult, MountCheck,
                                      ObstacleGridPipeline, PipelineConfig)
from ccpp_perception.tf_mount import TfMount


def pipeline_config(params: PerceptionParameters, pipeline: PipelineConfig) -> PipelineConfig:
    """Return `pipeline` with the camera mounting of `params`."""
    mount = CameraMount(params.camera_x, params.camera_y, params.camera_z, params.camera_roll,
                        params.camera_pitch, params.camera_yaw)
    return replace(pipeline, mount=mount)


class PerceptionNode(ManagedNode):
    """Turns ZED clouds into occupancy grids (a lifecycle node: ccpp_common.lifecycle)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('perception_node', **kwargs)
        self.params = declare_parameters(self, PerceptionParameters)
        self.pipeline_parameters = declare_parameters(self, PipelineConfig, mount=CameraMount())
        self.lawn_config = declare_parameters(self, LawnConfig)
        self.pipeline: Optional[ObstacleGridPipeline] = None
        apply_parameter_changes(self, PerceptionParameters, lambda: self.params,
                                self.apply_node_parameters)
        apply_parameter_changes(self, PipelineConfig, self.current_pipeline_config,
                                self.apply_pipeline_parameters)
        apply_parameter_changes(self, LawnConfig, lambda: self.lawn_config,
                                self.apply_lawn_parameters)
        if self.params.activate_on_start:
            self.start_now()

    def current_pipeline_config(self) -> PipelineConfig:
        return self.pipeline.config if self.pipeline else self.pipeline_parameters

    def configure(self) -> None:
        """Build (and warm up) the pipeline, the publishers and the cloud subscription."""
        frames = self.params.mount_check_frames
        self.recent_planes: Deque[np.ndarray] = deque(maxlen=frames)
        self.recent_fallbacks: Deque[bool] = deque(maxlen=frames)
        self.use_pipeline(pipeline_config(self.params, self.pipeline_parameters))
        self.pipeline.warm_up()
        self.clouds_received = 0
        self.clouds_rejected = 0
        self.grids_published = 0
        self.rejections: Dict[str, int] = {}
        self.rejected_since_log: Dict[str, int] = {}
        self.last_rejection_log = -1e9
        self.last_result: Optional[GridResult] = None
        self.fallbacks = 0
        self.mount_check: Optional[MountCheck] = None
        self.last_mount_warning = -1e9
        self.mount_warnings: List[str] = []
        make = self.make
        self.diagnostics_publisher = make(self.create_publisher(DiagnosticArray, '/diagnostics',
                                                                10))
        make(self.create_timer(1.0, self.publish_diagnostics))
        grid_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        self.grid_publisher = make(self.create_publisher(OccupancyGrid, self.params.grid_topic,
                                                         grid_qos))
        self.points_publisher = (make(self.create_publisher(
            PointCloud2, 'perception/obstacle_points', qos_profile_sensor_data))
            if self.params.publish_obstacle_points else None)
        self.lawn_publisher = make(self.create_publisher(OccupancyGrid,
                                                         self.params.lawn_grid_topic, grid_qos))
        self.class_publishers = {
            name: make(self.create_publisher(PointCloud2, f'perception/class_points/{name}',
                                             qos_profile_sensor_data))
            for name in ('lawn', 'not_lawn', 'obstacle')} if self.params.publish_class_clouds \
            else {}
        self.lawn_grids = 0
        self.clouds_without_colour = 0
        self.last_lawn: Optional[Dict[str, float]] = None
        # Clouds the middleware loses never reach on_cloud: its message-lost event counts them.
        self.clouds_lost = 0
        self.rate_since = (self.get_clock().now().nanoseconds * 1e-9, 0)  # (time, received)
        events = SubscriptionEventCallbacks(message_lost=self.on_clouds_lost)
        make(self.create_subscription(PointCloud2, self.params.cloud_topic, self.on_cloud,
                                      qos_profile_sensor_data, raw=True,
                                      event_callbacks=events))
        self.tf: Optional[TfMount] = None
        self.mount_source = 'parameters'
        if self.params.use_tf:
            self.tf = TfMount(self)
            if self.tf.static is not None:
                make(self.tf.subscription)
            self.get_logger().info(
                f'camera mounting: from TF ({self.params.base_frame} <- '
                f'{self.params.camera_frame}, via {self.tf.source}); the camera_* parameters '
                'until TF knows it')
        else:
            self.get_logger().info('camera mounting: the camera_* parameters (use_tf false)')

    def cleaned_up(self) -> None:
        self.pipeline = None

    def use_pipeline(self, config: PipelineConfig) -> None:
        """Run clouds through a pipeline of `config` from now on.

        Ground planes fitted under another mounting say nothing of this one: the mount check
        starts over.
        """
        self.pipeline = ObstacleGridPipeline(config)
        self.recent_planes.clear()
        self.recent_fallbacks.clear()

    def on_cloud(self, raw: bytes) -> None:
        if not self.active or self.pipeline is None:
            return  # inactive: no processing
        self.clouds_received += 1
        try:
            cloud = read_point_cloud(raw)
            points = xyz_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                              cloud.is_bigendian, cloud.data, cloud.row_step)
        except CloudRejected as reason:
            self.reject(reason.kind, str(reason))
            return
        except Exception as error:  # a CDR buffer that does not decode
            self.reject('undecodable', f'undecodable PointCloud2 ({type(error).__name__}: '
                                       f'{error})')
            return
        if cloud.frame_id != self.params.camera_frame:
            self.reject('wrong frame', f"cloud in frame '{cloud.frame_id}', expected "
                                       f"'{self.params.camera_frame}' (camera_frame)")
            return
        if self.tf is not None:
            self.follow_tf()
        if points.shape[0] == 1 and cloud.height == 1:
            points = points[0]  # unorganized: (N, 3), no pixel stride
        result = self.pipeline.process(points)
        self.last_result = result
        self.fallbacks += result.ground_source != 'ransac'
        self.check_ground(result)
        ros_stamp = Time(sec=cloud.stamp_sec, nanosec=cloud.stamp_nanosec)
        self.grid_publisher.publish(occupancy_grid(result.grid, self.pipeline.config, ros_stamp,
                                                   self.params.base_frame))
        self.grids_published += 1
        if self.points_publisher is not None:
            self.points_publisher.publish(xyz_cloud(result.obstacle_points, ros_stamp,
                                                    self.params.base_frame))
        if self.lawn_config.classify_lawn:
            self.publish_lawn(cloud, points, result, ros_stamp)

    def publish_lawn(self, cloud, points: np.ndarray, result: GridResult, stamp: Time) -> None:
        """Class the cloud's ground by colour; publish the lawn grid (and the class clouds)."""
        colours = rgb_view(cloud.fields, cloud.point_step, cloud.width, cloud.height,
                           cloud.data, cloud.row_step)
        if colours is None:
            self.clouds_without_colour += 1
            return
        if points.ndim == 2:
            colours = colours.reshape(-1)
        began = time.perf_counter()
        lawn = classify_lawn(points, colours, result.ground_plane, self.pipeline,
                             self.lawn_config)
        self.last_lawn = {'ms': 1000 * (time.perf_counter() - began),
                          'lawn': int((lawn.grid == LAWN).sum()),
                          'not_lawn': int((lawn.grid == NOT_LAWN).sum())}
        self.lawn_publisher.publish(occupancy_grid(lawn.grid, self.pipeline.config, stamp,
                                                   self.params.base_frame))
        self.lawn_grids += 1
        for name, part in (('lawn', lawn.lawn_points), ('not_lawn', lawn.other_ground_points),
                           ('obstacle', lawn.obstacle_points)):
            if name in self.class_publishers:
                self.class_publishers[name].publish(xyz_cloud(part, stamp,
                                                              self.params.base_frame))

    def on_clouds_lost(self, status) -> None:
        """Count clouds the middleware lost in transport, and log them as drops are logged."""
        self.clouds_lost += status.total_count_change
        self.log_drops('lost in transport', status.total_count_change,
                       f'{status.total_count_change} lost by the middleware '
                       f'({status.total_count} so far): too large or too fast for the '
                       'transport (docs/benchmark.md, section 3)')

    def follow_tf(self) -> None:
        """Put the mounting TF gives in force when it differs from the one in use."""
        assert self.tf is not None and self.pipeline is not None
        mount = self.tf.mount(self.params.base_frame, self.params.camera_frame)
        if mount is None:
            return
        current = self.pipeline.config.mount
        if self.mount_source == 'tf' and all(
                abs(getattr(mount, a) - getattr(current, a)) < 1e-6
                for a in ('x', 'y', 'z', 'roll', 'pitch', 'yaw')):
            return
        self.use_pipeline(replace(self.pipeline.config, mount=mount))
        self.mount_source = 'tf'
        self.get_logger().info(
            f'camera mounting from TF: x={mount.x:.3f} y={mount.y:.3f} z={mount.z:.3f} '
            f'roll={mount.roll:.3f} pitch={mount.pitch:.3f} yaw={mount.yaw:.3f}')

    def check_ground(self, result: GridResult) -> None:
        """Warn when the fitted ground disagrees with the mounting, or keeps falling back to it.

        Over the last mount_check_frames clouds: the median fitted plane against the mounting's
        z = 0 (with the mounting it implies in the message), and the share of clouds whose
        ground fell back to the mounting's plane.
        """
        p = self.params
        fell_back = result.ground_source != 'ransac'
        self.recent_fallbacks.append(fell_back)
        if not fell_back:
            self.recent_planes.append(result.ground_plane)
        warnings = []
        if len(self.recent_planes) >= max(2, p.mount_check_frames // 2):
            plane = np.median(np.array(self.recent_planes), axis=0)
            check = self.mount_check = check_mount(plane, self.pipeline.config.mount)
            if check.tilt > p.mount_check_tilt or abs(check.height) > p.mount_check_height:
                e = check.estimate
                warnings.append(
                    f'the fitted ground disagrees with the camera mounting: tilted '
                    f'{math.degrees(check.tilt):.1f} deg (limit '
                    f'{math.degrees(p.mount_check_tilt):.1f}), {check.height:+.3f} m from '
                    f'base_link z = 0 (limit {p.mount_check_height}), median of the last '
                    f'{len(self.recent_planes)} fits. The ground implies camera_x={e.x:.3f} '
                    f'camera_y={e.y:.3f} camera_z={e.z:.3f} camera_roll={e.roll:.3f} '
                    f'camera_pitch={e.pitch:.3f} camera_yaw={e.yaw:.3f}: set these (or fix '
                    'the TF) if the robot stands on level ground')
        full = len(self.recent_fallbacks) == self.recent_fallbacks.maxlen
        fallbacks = sum(self.recent_fallbacks)
        if full and fallbacks > len(self.recent_fallbacks) / 2:
            warnings.append(f"the ground fell back to the mounting's plane in {fallbacks} of "
                            f'the last {len(self.recent_fallbacks)} clouds: no ground where the '
                            'mounting puts it; check camera_z and camera_pitch')
        now = self.get_clock().now().nanoseconds * 1e-9
        self.mount_warnings = warnings
        if warnings and now - self.last_mount_warning >= 10.0:
            for text in warnings:
                self.get_logger().warning(text)
            self.last_mount_warning = now

    def apply_node_parameters(self, params: PerceptionParameters, changed: Set[str]) -> None:
        """Put a new camera mounting in force (topics and frames are read-only)."""
        self.params = params
        if self.pipeline is not None:
            self.use_pipeline(pipeline_config(params, self.pipeline.config))
            self.mount_source = 'parameters'  # until TF, where it is used, says otherwise
        self.get_logger().info(f'parameters changed: {", ".join(sorted(changed))}')

    def apply_lawn_parameters(self, config: LawnConfig, changed: Set[str]) -> None:
        """Class the next clouds with the changed thresholds."""
        self.lawn_config = config
        self.get_logger().info(f'parameters changed: {", ".join(sorted(changed))}')

    def apply_pipeline_parameters(self, config: PipelineConfig, changed: Set[str]) -> None:
        """Rebuild the pipeline with the changed settings."""
        self.pipeline_parameters = config
        if self.pipeline is not None:
            self.use_pipeline(config)
        self.get_logger().info(f'parameters changed: {", ".join(sorted(changed))}')

    def reject(self, kind: str, detail: str) -> None:
        """Count a dropped cloud under `kind`; log it with the other drops (see log_drops)."""
        self.clouds_rejected += 1
        self.last_rejection = detail
        self.rejections[kind] = self.rejections.get(kind, 0) + 1
        self.log_drops(kind, 1, detail)

    def log_drops(self, kind: str, count: int, detail: str) -> None:
        """Log drops at most every 5 s, with every count since the last line."""
        self.rejected_since_log[kind] = self.rejected_since_log.get(kind, 0) + count
        now = self.get_clock().now().nanoseconds * 1e-9
        if now - self.last_rejection_log >= 5.0:
            counts = ', '.join(f'{n} {name}' for name, n in
                               sorted(self.rejected_since_log.items()))
            self.get_logger().warning(f'dropped clouds since the last line: {counts}; the last '
                                      f'one: {detail}')
            self.rejected_since_log = {}
            self.last_rejection_log = now

    def publish_diagnostics(self) -> None:
        """Publish the clouds in and out, drops per reason, the last frame's stage times."""
        processed = self.clouds_received - self.clouds_rejected
        now = self.get_clock().now().nanoseconds * 1e-9
        since, count = self.rate_since
        rate = (self.clouds_received - count) / (now - since) if now > since else 0.0
        self.rate_since = (now, self.clouds_received)
        entry = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.clouds_rejected or self.clouds_lost
            else DiagnosticStatus.OK, name='ccpp_perception: clouds', hardware_id='ccpp',
            message=f'{self.clouds_rejected} of {self.clouds_received} clouds dropped, '
                    f'{self.clouds_lost} lost in transport')
        values = [('mount_source', self.mount_source),
                  ('clouds_received', self.clouds_received),
                  ('clouds_lost_in_transport', self.clouds_lost),
                  ('clouds_per_second', f'{rate:.1f}'),
                  ('grids_published', self.grids_published),
                  ('ground_fallback_rate', f'{self.fallbacks / processed:.3f}' if processed
                   else 'n/a')]
        values += [(f'dropped: {kind}', count) for kind, count in sorted(self.rejections.items())]
        if self.mount_check is not None:
            check, e = self.mount_check, self.mount_check.estimate
            values += [('mount_check_tilt_deg', f'{math.degrees(check.tilt):.2f}'),
                       ('mount_check_ground_height_m', f'{check.height:+.3f}'),
                       ('mount_estimate', f'x={e.x:.3f} y={e.y:.3f} z={e.z:.3f} '
                        f'roll={e.roll:.3f} pitch={e.pitch:.3f} yaw={e.yaw:.3f}')]
        mount = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.mount_warnings else
            DiagnosticStatus.OK, name='ccpp_perception: camera mounting', hardware_id='ccpp',
            message='; '.join(self.mount_warnings) or 'the ground agrees')
        values += [('lawn_grids_published', self.lawn_grids),
                   ('clouds_without_rgb (no lawn grid)', self.clouds_without_colour)]
        if self.last_lawn is not None:
            values += [('last_lawn_cells', self.last_lawn['lawn']),
                       ('last_not_lawn_cells', self.last_lawn['not_lawn']),
                       ('last_frame_ms: lawn', f'{self.last_lawn["ms"]:.2f}')]
        if self.last_result is not None:
            values.append(('last_ground_source', self.last_result.ground_source))
            values += [(f'last_frame_ms: {stage}', f'{1000 * seconds:.2f}')
                       for stage, seconds in self.last_result.stage_seconds.items()]
        entry.values = [KeyValue(key=key, value=str(value)) for key, value in values]
        array = DiagnosticArray(status=[entry, mount])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(array)


def main(args=None) -> None:
    # SIGINT while numba compiles the warm-up would raise inside an llvmlite callback and print a
    # traceback: the node's own handler ends the spin once construction is done instead.
    run_node(PerceptionNode, 'perception_node', args, own_sigint=True)


if __name__ == '__main__':
    main()
