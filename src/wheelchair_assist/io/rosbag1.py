"""ROS 1 bags read in pure Python with the ``rosbags`` package (the ``perception`` extra); no ROS needed.

:func:`open_bag` opens a ``.bag`` file, or a ``.zip`` holding one (extracted into a temporary
directory for as long as the bag is open, never next to the data). Message types the bag defines
itself (such as ``leg_tracker/msg/Person``) are registered from the definitions stored in the bag.

The converters turn messages into plain values: :func:`scan_from_msg` (``sensor_msgs/LaserScan`` to
:class:`~wheelchair_assist.io.scans.RawScan`), :func:`positions_from_msg` (points of ``PoseArray``,
``Pose``, ``PoseStamped``, ``PointStamped``, leg_tracker's ``Person`` / ``PersonArray``...) and
:func:`pose2d_from_msg` (the planar pose of ``nav_msgs/Odometry``, ``PoseStamped``,
``PoseWithCovarianceStamped`` or a ``TransformStamped``). Times are seconds.
"""

from __future__ import annotations

import math
import tempfile
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import FloatArray
from .scans import RawScan
from .trajectories import DataFormatError

LASER_SCAN = "sensor_msgs/msg/LaserScan"


@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: its message type (``pkg/msg/Name``) and its number of messages."""

    msgtype: str
    count: int


class Bag:
    """An open ROS 1 bag (use :func:`open_bag`); messages are deserialised on demand."""

    def __init__(self, reader: Any, typestore: Any, source: str) -> None:
        self._reader = reader
        self._typestore = typestore
        self.source = source

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Every topic with its message type and count."""
        out: dict[str, TopicInfo] = {}
        for c in self._reader.connections:
            prev = out.get(c.topic)
            n = int(getattr(c, "msgcount", 0)) + (prev.count if prev else 0)
            out[c.topic] = TopicInfo(c.msgtype, n)
        return out

    @property
    def start_time(self) -> float:
        return float(self._reader.start_time) * 1e-9

    @property
    def end_time(self) -> float:
        return float(self._reader.end_time) * 1e-9

    @property
    def duration(self) -> float:
        """Recording duration (s)."""
        return self.end_time - self.start_time

    def topics_of_type(self, msgtype: str) -> list[str]:
        """The topics carrying ``msgtype`` (e.g. :data:`LASER_SCAN`), sorted."""
        return sorted(t for t, info in self.topics.items() if info.msgtype == msgtype)

    def require_topic(self, topic: str) -> TopicInfo:
        """The topic's info, or a :class:`DataFormatError` naming the bag and the topics it has."""
        info = self.topics.get(topic)
        if info is None:
            have = ", ".join(f"{t} ({i.msgtype})" for t, i in sorted(self.topics.items()))
            raise DataFormatError(f"{self.source}: no topic {topic!r}; the bag has: {have}")
        return info

    def messages(
        self, topics: Sequence[str], start: float | None = None, stop: float | None = None
    ) -> Iterator[tuple[str, float, Any]]:
        """``(topic, bag time (s), message)`` in bag-time order for ``topics`` in ``[start, stop)`` (s)."""
        for t in topics:
            self.require_topic(t)
        conns = [c for c in self._reader.connections if c.topic in set(topics)]
        kw: dict[str, int] = {}
        if start is not None:
            kw["start"] = round(start * 1e9)
        if stop is not None:
            kw["stop"] = round(stop * 1e9)
        try:
            for c, t_ns, raw in self._reader.messages(connections=conns, **kw):
                yield c.topic, t_ns * 1e-9, self._typestore.deserialize_ros1(raw, c.msgtype)
        except DataFormatError:
            raise
        except Exception as exc:  # rosbags raises its own error types for damaged chunks
            raise DataFormatError(f"{self.source}: cannot read messages: {exc}") from None

    def scans(
        self, topic: str, start: float | None = None, stop: float | None = None, limit: int | None = None
    ) -> Iterator[RawScan]:
        """The ``sensor_msgs/LaserScan`` messages of ``topic`` as :class:`RawScan` values."""
        info = self.require_topic(topic)
        if info.msgtype != LASER_SCAN:
            raise DataFormatError(f"{self.source}: topic {topic!r} is {info.msgtype}, not {LASER_SCAN}")
        for n, (_, t, msg) in enumerate(self.messages([topic], start, stop)):
            if limit is not None and n >= limit:
                return
            yield scan_from_msg(msg, t)


def _msgdef_text(conn: Any) -> str:
    md = conn.msgdef
    return str(getattr(md, "data", md))


def _make_typestore(reader: Any) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    extra: dict[str, Any] = {}
    for c in reader.connections:
        if c.msgtype not in store.types:
            extra.update(get_types_from_msg(_msgdef_text(c), c.msgtype))
    if extra:
        store.register(extra)
    return store


@contextmanager
def open_bag(path: str | Path) -> Iterator[Bag]:
    """Open a ROS 1 bag (``.bag``, or a ``.zip`` holding one ``.bag``); errors name the file."""
    p = Path(path)
    if not p.exists():
        raise DataFormatError(f"{p}: no such file")
    try:
        from rosbags.rosbag1 import Reader
    except ImportError:
        raise DataFormatError(f"{p}: reading ROS 1 bags needs the rosbags package (pip install rosbags)") from None
    with ExitStack() as stack:
        bag_file = p
        if zipfile.is_zipfile(p):
            with zipfile.ZipFile(p) as zf:
                members = [m for m in zf.namelist() if m.endswith(".bag") and not m.startswith("__MACOSX")]
                if len(members) != 1:
                    raise DataFormatError(f"{p}: expected one .bag inside the zip, found {members or 'none'}")
                tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="wa-bag-"))
                bag_file = Path(zf.extract(members[0], tmp))
        try:
            reader = stack.enter_context(Reader(bag_file))
            store = _make_typestore(reader)
        except Exception as exc:
            raise DataFormatError(f"{p}: not a readable ROS 1 bag: {exc}") from None
        yield Bag(reader, store, str(p))


# --------------------------------------------------------------------------------------------------
# message converters


def _stamp(header: Any) -> float:
    st = header.stamp
    return float(st.sec) + float(st.nanosec) * 1e-9


def scan_from_msg(msg: Any, t_record: float = math.nan) -> RawScan:
    """A ``sensor_msgs/LaserScan`` message as a :class:`RawScan` (ranges unvalidated)."""
    return RawScan(
        ranges=np.asarray(msg.ranges, dtype=float).copy(),
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        range_min=float(msg.range_min),
        range_max=float(msg.range_max),
        stamp=_stamp(msg.header),
        frame_id=str(msg.header.frame_id),
        t_record=float(t_record),
    )


def _xy(point: Any) -> tuple[float, float]:
    return float(point.x), float(point.y)


def positions_from_msg(msg: Any) -> tuple[str, list[int], FloatArray]:
    """The positions a message holds: ``(frame_id, ids, xy (K, 2))``; ids are -1 when the type has none.

    Understood: ``PoseArray`` (its poses), ``Pose``, ``PoseStamped``, ``Point``, ``PointStamped``, and
    types with a ``pose`` and an ``id`` (leg_tracker's ``Person``) or a ``people`` list of them.
    """
    frame = str(msg.header.frame_id) if hasattr(msg, "header") else ""
    items: list[tuple[int, tuple[float, float]]] = []
    if hasattr(msg, "poses"):  # PoseArray
        items = [(-1, _xy(p.position)) for p in msg.poses]
    elif hasattr(msg, "people"):  # PersonArray
        items = [(int(getattr(p, "id", -1)), _xy(p.pose.position)) for p in msg.people]
    elif hasattr(msg, "pose") and hasattr(msg.pose, "position"):  # Person, PoseStamped
        items = [(int(getattr(msg, "id", -1)), _xy(msg.pose.position))]
    elif hasattr(msg, "position"):  # Pose
        items = [(-1, _xy(msg.position))]
    elif hasattr(msg, "point"):  # PointStamped
        items = [(-1, _xy(msg.point))]
    elif hasattr(msg, "x") and hasattr(msg, "y"):  # Point
        items = [(-1, _xy(msg))]
    else:
        raise DataFormatError(f"cannot take positions from a {getattr(msg, '__msgtype__', type(msg).__name__)}")
    ids = [i for i, _ in items]
    xy = np.array([p for _, p in items], dtype=float).reshape(-1, 2)
    return frame, ids, xy


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rad) of a quaternion's rotation about z, for a planar pose."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose2d_from_msg(msg: Any) -> tuple[str, str, FloatArray]:
    """``(frame_id, child_frame_id, (x, y, theta))`` of an odometry-like message.

    Understood: ``nav_msgs/Odometry``, ``PoseStamped``, ``PoseWithCovarianceStamped`` and
    ``TransformStamped`` (one element of a ``tf2_msgs/TFMessage``).
    """
    frame = str(msg.header.frame_id) if hasattr(msg, "header") else ""
    child = str(getattr(msg, "child_frame_id", ""))
    if hasattr(msg, "transform"):
        tr, q = msg.transform.translation, msg.transform.rotation
    else:
        pose = msg.pose
        if hasattr(pose, "pose"):  # Odometry / PoseWithCovarianceStamped
            pose = pose.pose
        tr, q = pose.position, pose.orientation
    yaw = yaw_from_quaternion(float(q.x), float(q.y), float(q.z), float(q.w))
    return frame, child, np.array([float(tr.x), float(tr.y), yaw])


def read_odometry(bag: Bag, topic: str, child_frame: str | None = None) -> tuple[FloatArray, FloatArray]:
    """Bag times ``(K,)`` (s) and planar poses ``(K, 3)`` of an odometry topic, sorted by time.

    For a ``tf`` topic, only the transforms whose child frame is ``child_frame`` are kept (required).
    """
    times: list[float] = []
    poses: list[FloatArray] = []
    info = bag.require_topic(topic)
    is_tf = info.msgtype.startswith("tf2_msgs/") or info.msgtype.startswith("tf/")
    if is_tf and not child_frame:
        raise DataFormatError(f"{bag.source}: {topic} is {info.msgtype}: give the child frame to follow")
    for _, t, msg in bag.messages([topic]):
        if is_tf:
            for tr in msg.transforms:
                if str(tr.child_frame_id).lstrip("/") == str(child_frame).lstrip("/"):
                    times.append(t)
                    poses.append(pose2d_from_msg(tr)[2])
        else:
            times.append(t)
            poses.append(pose2d_from_msg(msg)[2])
    if not times:
        raise DataFormatError(f"{bag.source}: no odometry poses on {topic}")
    order = np.argsort(times, kind="stable")
    return np.asarray(times)[order], np.asarray(poses)[order]


__all__ = [
    "LASER_SCAN",
    "Bag",
    "TopicInfo",
    "open_bag",
    "pose2d_from_msg",
    "positions_from_msg",
    "read_odometry",
    "scan_from_msg",
    "yaw_from_quaternion",
]
