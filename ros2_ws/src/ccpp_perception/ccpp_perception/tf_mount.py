"""The camera mounting from TF: base_frame <- the cloud's frame, as the robot's URDF publishes it.

On a ROS 2 install, tf2_ros's Buffer and TransformListener answer the lookup. Where tf2_ros is
absent (ROS 2 from PyPI wheels), `StaticTransforms` keeps what /tf_static says, which is where a
camera mounting lives (robot_state_publisher publishes fixed joints there), and composes the
chain from the cloud's frame up to base_frame. Rotations follow REP-103; the mounting comes back
as a CameraMount (CameraMount.from_pose).
"""

from typing import Dict, Optional, Tuple

import numpy as np

from ccpp_perception.pipeline import CameraMount


def quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Return the rotation matrix of a quaternion (x, y, z, w), normalised first."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_quat([x, y, z, w]).as_matrix()


class StaticTransforms:
    """The fixed transforms of /tf_static, by child frame, composed into chains on lookup."""

    def __init__(self) -> None:
        self.parents: Dict[str, Tuple[str, np.ndarray, np.ndarray]] = {}

    def add(self, message) -> None:
        """Take every transform of a tf2_msgs/TFMessage."""
        for t in message.transforms:
            r, v = t.transform.rotation, t.transform.translation
            self.parents[t.child_frame_id.lstrip('/')] = (
                t.header.frame_id.lstrip('/'), quaternion_matrix(r.x, r.y, r.z, r.w),
                np.array([v.x, v.y, v.z]))

    def lookup(self, target: str, source: str) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """Return (R, t) taking `source` frame points into `target`, or None when unknown."""
        rotation, translation = np.eye(3), np.zeros(3)
        frame, seen = source, set()
        while frame != target:
            if frame in seen or frame not in self.parents:
                return None
            seen.add(frame)
            parent, r, t = self.parents[frame]
            rotation, translation = r @ rotation, r @ translation + t
            frame = parent
        return rotation, translation


class TfMount:
    """Look up the camera mounting in TF: tf2_ros where installed, else /tf_static alone."""

    def __init__(self, node) -> None:
        self.node = node
        try:
            import tf2_ros
        except ImportError:
            tf2_ros = None
        if tf2_ros is not None:
            self.source = 'tf2_ros'
            self.buffer = tf2_ros.Buffer()
            self.listener = tf2_ros.TransformListener(self.buffer, node)
            self.static: Optional[StaticTransforms] = None
        else:
            from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
            from tf2_msgs.msg import TFMessage
            self.source = '/tf_static (tf2_ros is not installed)'
            self.static = StaticTransforms()
            qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self.subscription = node.create_subscription(TFMessage, '/tf_static',
                                                         self.static.add, qos)

    def mount(self, base_frame: str, camera_frame: str) -> Optional[CameraMount]:
        """Return the camera frame's pose in base_frame, or None while TF does not know it."""
        if self.static is not None:
            found = self.static.lookup(base_frame, camera_frame)
            return None if found is None else CameraMount.from_pose(*found)
        from rclpy.time import Time
        try:
            t = self.buffer.lookup_transform(base_frame, camera_frame, Time()).transform
        except Exception:  # tf2's LookupException, ConnectivityException, ExtrapolationException
            return None
        r, v = t.rotation, t.translation
        return CameraMount.from_pose(quaternion_matrix(r.x, r.y, r.z, r.w),
                                     np.array([v.x, v.y, v.z]))
