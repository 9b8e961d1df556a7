"""QoS profiles between rclpy and rosbag2 metadata (offered_qos_profiles), both ways.

The numeric values of the policies are the same in rclpy, rmw and rosbags.
"""

from typing import Sequence

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

INFINITE = (2147483647, 4294967295)


def qos_to_bag(profiles: Sequence[QoSProfile]) -> list:
    """Return rosbags Qos entries of rclpy profiles, as rosbag2 stores offered QoS."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    return [Qos(QosHistory(int(q.history)), int(q.depth), QosReliability(int(q.reliability)),
                QosDurability(int(q.durability)), QosTime(*INFINITE), QosTime(*INFINITE),
                QosLiveliness(int(q.liveliness)), QosTime(*INFINITE), False) for q in profiles]


def qos_from_bag(offered: Sequence) -> QoSProfile:
    """Return the QoS to republish with: the first offered profile's reliability and durability."""
    qos = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST)
    if offered:
        first = offered[0]
        if first.reliability.value in (1, 2):
            qos.reliability = ReliabilityPolicy(first.reliability.value)
        if first.durability.value in (1, 2):
            qos.durability = DurabilityPolicy(first.durability.value)
        qos.depth = max(int(first.depth or 10), 10)
    return qos
