"""A simulated chair over ROS 2 (``wheelchair-assist ros-sim SCENARIO``): the simulator's laser, odometry,
people and simulated user on real topics, and the chair moved by whatever ``cmd_vel`` says.

One simulation step (the scenario's control period) does, in simulated time ``t``:

1. publish ``/clock`` = ``t`` (nodes started with ``use_sim_time:=true`` follow it), the odometry, the
   scan when the laser is due, the people in sight (``--people``), and the simulated user's joystick for
   the chair's pose (its route, driver and impairment; ``--joystick real`` leaves ``joy`` to a real
   joystick driver);
2. wait until the step's wall-clock deadline (``dt / rate``), taking in ``cmd_vel`` meanwhile;
3. move the chair by the newest command with :meth:`~wheelchair_assist.sim.Episode.advance` (contacts,
   people, events); a command older than ``cmd_timeout`` counts as zero, as a base's watchdog would.

Before the first step the clock stays at 0 (and the step-0 messages are repeated) until the node's first
command arrives, at most 5 s. The episode ends as the simulator's does (goal reached, timeout, or
collision when the scenario says so); the report gives the outcome, the collisions, the encroachments and
the user's exertion. The assistant is the node's, reached over DDS: the episode's own is never stepped.
"""

from __future__ import annotations

import array
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Joy, LaserScan

from ..geometry import FloatArray, compose, inverse
from ..sim import Collision, Encroachment, Episode, World, beam_angles
from ..sim.odometry import OdometryDrift
from .convert import joy_message_axes, quaternion_of_yaw, seconds_to_stamp
from .params import JoyConfig, TopicsConfig


@dataclass(frozen=True)
class SimReport:
    """How a run over ROS ended; times in s (simulated unless named ``wall``)."""

    scenario: str
    seed: int
    outcome: str
    duration: float
    wall_s: float
    steps: int
    collisions: int
    wall_collisions: int
    person_collisions: int
    encroachments: int
    exertion: float
    commands: int
    steps_without_command: int
    goal_distance: float
    #: With drifting odometry (``odom_drift``): the odometry's largest and last position error (m) against
    #: the true pose, and the trajectory, rows ``(t, true x, y, theta, odometry x, y, theta)`` per step.
    odom_error_max_m: float = 0.0
    odom_error_final_m: float = 0.0
    trajectory: tuple[tuple[float, ...], ...] = ()

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_s if self.wall_s > 0 else math.nan

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "real_time_factor": self.real_time_factor}

    def render(self) -> str:
        return "\n".join(
            [
                f"{self.scenario} (seed {self.seed}): {self.outcome} after {self.duration:.2f} s "
                f"({self.wall_s:.1f} s wall, {self.real_time_factor:.2f}x real time)",
                f"collisions {self.collisions} (walls {self.wall_collisions}, people {self.person_collisions}), "
                f"encroachments {self.encroachments}, exertion {self.exertion:.2f}",
                f"{self.commands} commands received; {self.steps_without_command} of {self.steps} steps without a "
                f"fresh command; {self.goal_distance:.2f} m from the goal",
            ]
            + (
                [
                    f"drifting odometry: {self.odom_error_final_m:.3f} m off at the end, "
                    f"{self.odom_error_max_m:.3f} m at most"
                ]
                if self.trajectory
                else []
            )
        )


def _stamp(msg: Any, t: float, frame: str) -> None:
    sec, nsec = seconds_to_stamp(t)
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
    msg.header.frame_id = frame


def _pose(x: float, y: float, theta: float) -> Any:
    p = Pose()
    p.position.x, p.position.y = float(x), float(y)
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quaternion_of_yaw(float(theta))
    return p


class SimBridge:
    """The simulated chair of a :class:`~wheelchair_assist.sim.World` on ROS 2 topics (module docstring).

    ``rate`` is the simulated seconds per wall-clock second (1: real time). Topic names and the joystick
    mapping are the node's (:class:`TopicsConfig`, :class:`JoyConfig`), so both agree by default.
    ``odom_drift`` makes the published odometry drift from the true pose by that model (seeded by
    ``drift_seed``), as a real chair's wheels do; the laser still sees from the true pose, and the people
    (``publish_people``) are published in that drifting odometry frame, as a chair's tracker would give
    them. The scenario's goals are places of the world: with ``node.localization: icp`` they are in the
    map, the scenario's own frame.
    """

    def __init__(
        self,
        world: World,
        *,
        seed: int = 0,
        rate: float = 1.0,
        publish_people: bool = False,
        joystick: str = "sim",
        topics: TopicsConfig | None = None,
        joy: JoyConfig | None = None,
        cmd_vel_stamped: bool = True,
        cmd_timeout: float = 0.5,
        world_frame: str = "odom",
        base_frame: str = "base_link",
        laser_frame: str = "laser",
        context: Any = None,
        namespace: str = "",
        odom_drift: OdometryDrift | None = None,
        drift_seed: int = 0,
    ) -> None:
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f"rate must be > 0 (simulated s per wall s), got {rate}")
        if joystick not in ("sim", "real"):
            raise ValueError(f"joystick must be sim or real, got {joystick!r}")
        self.world = world
        # The episode moves the chair and the people; its own assistant is never stepped.
        self.episode = Episode(world, planner="direct")
        self.seed = seed
        self.rate = rate
        self.publish_people = publish_people
        self.simulated_user = joystick == "sim"
        self.topics = topics if topics is not None else TopicsConfig()
        self.joy_config = joy if joy is not None else JoyConfig()
        self.cmd_timeout = cmd_timeout
        self.handshake_s = 5.0
        self._sent: list[tuple[Any, Any]] = []  # the last step's messages, for the handshake
        self.frames = (world_frame, base_frame, laser_frame)
        self.node: Any = Node("wheelchair_assist_sim", context=context, namespace=namespace)
        reliable = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        n = self.node
        t = self.topics
        self.clock_pub = n.create_publisher(Clock, "/clock", reliable)
        self.odom_pub = n.create_publisher(Odometry, t.odom, reliable)
        self.scan_pub = n.create_publisher(LaserScan, t.scan, reliable)
        self.joy_pub = n.create_publisher(Joy, t.joy, reliable)
        self.people_pub = n.create_publisher(PoseArray, t.people, reliable)
        self.goals_pub = n.create_publisher(PoseArray, t.goals, latched)
        cmd_type = TwistStamped if cmd_vel_stamped else Twist
        self._stamped = cmd_vel_stamped
        n.create_subscription(cmd_type, t.cmd_vel, self._on_cmd, reliable)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(n)
        self._cmd = (0.0, 0.0)
        self._cmd_t = -math.inf
        self._commands = 0
        lc = world.laser
        self._angles = beam_angles(lc.fov_deg, lc.beams)
        self._laser_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(5)[4])
        self.odom_drift = odom_drift
        self.drift_seed = drift_seed
        self._drift_rng = np.random.default_rng(drift_seed)
        self._odom = np.zeros(3)  # the odometry's pose (its own frame, starting at the true start pose)
        self._true_before = np.zeros(3)
        self._trajectory: list[tuple[float, ...]] = []

    def _advance_odometry(self) -> FloatArray:
        """The odometry's pose for the chair's newest true pose (called once per step): the true pose
        without drift; with it, the last odometry pose moved by the step's motion with the drift's noise
        and biases."""
        ep = self.episode
        if self.odom_drift is None:
            return np.asarray(ep.pose, dtype=float)
        true = np.asarray(ep.pose, dtype=float).copy()
        self._odom = true if ep.k == 0 else self.odom_drift.step(self._odom, self._true_before, true, self._drift_rng)
        self._trajectory.append((float(ep.t), *map(float, true), *map(float, self._odom)))
        self._true_before = true
        return self._odom

    def _on_cmd(self, msg: Any) -> None:
        twist = msg.twist if self._stamped else msg
        v, w = float(twist.linear.x), float(twist.angular.z)
        if math.isfinite(v) and math.isfinite(w):
            self._cmd = (v, w)
            self._cmd_t = self.episode.t
            self._commands += 1

    # -- publishing ---------------------------------------------------------------------------------

    def _publish(self, pub: Any, msg: Any) -> None:
        pub.publish(msg)
        self._sent.append((pub, msg))

    def _publish_state(self, exertion: list[float]) -> None:
        ep = self.episode
        self._sent = []
        t = ep.t
        world_frame, base_frame, laser_frame = self.frames
        sec, nsec = seconds_to_stamp(t)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = sec, nsec
        self._publish(self.clock_pub, clock)
        odom = Odometry()
        _stamp(odom, t, world_frame)
        odom.child_frame_id = base_frame
        odom_pose = self._advance_odometry()
        odom.pose.pose = _pose(*odom_pose)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = float(ep.v), float(ep.omega)
        self._publish(self.odom_pub, odom)
        if ep.k % ep.scan_every == 0:
            self._publish(self.scan_pub, self._scan(t, laser_frame))
        if self.publish_people:
            people, _ = ep.visible_people(ep.people.snapshot())
            msg = PoseArray()
            _stamp(msg, t, world_frame)
            # the world in the odometry's frame (the identity without drift)
            world_in_odom = compose(odom_pose, inverse(np.asarray(ep.pose, dtype=float)))
            placed = [compose(world_in_odom, np.array([p.x, p.y, p.theta])) for p in people]
            msg.poses = [_pose(*q) for q in placed]
            self._publish(self.people_pub, msg)
        if self.simulated_user:
            cmd = ep.user.act(ep.pose, ep.dt)
            exertion.append(cmd.effort)
            self._publish(self.joy_pub, self._joy(cmd.jx, cmd.jy, t))

    def _joy(self, jx: float, jy: float, t: float) -> Any:
        axes, buttons = joy_message_axes(jx, jy, self.joy_config)
        joy = Joy()
        _stamp(joy, t, "joy")
        joy.axes = array.array("f", axes)
        joy.buttons = array.array("i", buttons)
        return joy

    def _scan(self, t: float, frame: str) -> Any:
        ep = self.episode
        lc = self.world.laser
        snap = ep.people.snapshot()
        ranges: FloatArray = ep.laser.scan(
            ep.pose, self.world.walls.segments, snap.xy[snap.present], snap.heading[snap.present], self._laser_rng
        )
        msg = LaserScan()
        _stamp(msg, t, frame)
        msg.angle_min = float(self._angles[0])
        msg.angle_max = float(self._angles[-1])
        msg.angle_increment = float(self._angles[1] - self._angles[0])
        msg.scan_time = 1.0 / lc.rate_hz
        msg.range_min, msg.range_max = float(lc.min_range), float(lc.max_range)
        r = array.array("f")
        r.frombytes(np.asarray(ranges, dtype=np.float32).tobytes())
        msg.ranges = r
        return msg

    def _publish_goals(self) -> None:
        msg = PoseArray()
        _stamp(msg, 0.0, self.frames[0])
        msg.poses = [_pose(*g) for g in np.asarray(self.world.preset_goals, dtype=float).reshape(-1, 3)]
        self.goals_pub.publish(msg)

    # -- running ------------------------------------------------------------------------------------

    def wait_for_node(self, timeout: float) -> bool:
        """Wait (wall clock) until something publishes ``cmd_vel`` and, with the simulated user, something
        subscribes to ``joy``; False on timeout."""
        n = self.node
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ready = n.count_publishers(self._resolved(self.topics.cmd_vel)) > 0
            if self.simulated_user:
                ready = ready and n.count_subscribers(self._resolved(self.topics.joy)) > 0
            if ready:
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return False

    def _resolved(self, topic: str) -> str:
        return str(self.node.resolve_topic_name(topic))

    def run(self, max_wall_s: float | None = None) -> SimReport:
        """Run one episode from ``reset(seed)`` to its end (or ``max_wall_s`` of wall time)."""
        ep = self.episode
        ep.reset(self.seed)
        self._drift_rng = np.random.default_rng(self.drift_seed)
        self._trajectory = []
        self._cmd, self._cmd_t, self._commands = (0.0, 0.0), -math.inf, 0
        self._publish_goals()
        exertion: list[float] = []
        stale = 0
        self._publish_state(exertion)
        # Hold the clock at 0, repeating the step-0 messages, until the node answers (DDS matching takes a
        # moment after discovery).
        handshake_end = time.monotonic() + self.handshake_s
        while self._commands == 0 and time.monotonic() < handshake_end:
            self.executor.spin_once(timeout_sec=0.05)
            for pub, msg in self._sent:
                pub.publish(msg)
        wall0 = time.monotonic()
        step_wall = ep.dt / self.rate
        while not ep.done:
            deadline = wall0 + (ep.k + 1) * step_wall
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    break
                self.executor.spin_once(timeout_sec=remaining)
            if max_wall_s is not None and time.monotonic() - wall0 > max_wall_s:
                break
            if ep.t - self._cmd_t > self.cmd_timeout:
                v, w = 0.0, 0.0
                stale += 1
            else:
                v, w = self._cmd
            ep.advance(v, w)
            self._publish_state(exertion)
        wall = time.monotonic() - wall0
        if self.simulated_user:
            self.joy_pub.publish(self._joy(0.0, 0.0, ep.t))
        collisions = [e for e in ep.events if isinstance(e, Collision)]
        goal = self.world.chair_goal
        traj = np.asarray(self._trajectory, dtype=float).reshape(-1, 7)
        errors = np.hypot(traj[:, 1] - traj[:, 4], traj[:, 2] - traj[:, 5]) if traj.shape[0] else np.zeros(1)
        return SimReport(
            scenario=self.world.name,
            seed=self.seed,
            outcome=ep.outcome.value if ep.outcome is not None else "stopped",
            duration=ep.t,
            wall_s=wall,
            steps=ep.k,
            collisions=len(collisions),
            wall_collisions=sum(1 for c in collisions if c.kind == "wall"),
            person_collisions=sum(1 for c in collisions if c.kind == "person"),
            encroachments=sum(1 for e in ep.events if isinstance(e, Encroachment)),
            exertion=float(sum(exertion)),
            commands=self._commands,
            steps_without_command=stale,
            goal_distance=float(math.hypot(ep.pose[0] - goal[0], ep.pose[1] - goal[1])),
            odom_error_max_m=float(errors.max()),
            odom_error_final_m=float(errors[-1]),
            trajectory=tuple(self._trajectory),
        )

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def run_sim(
    scenario: str,
    *,
    params_path: str | None = None,
    seed: int = 0,
    rate: float = 1.0,
    people: bool = False,
    joystick: str = "sim",
    timeout: float | None = None,
    wait: float = 30.0,
    json_out: str | None = None,
    data_dir: str | None = None,
    ros_args: Sequence[str] = (),
    odom_drift: int | None = None,
) -> int:
    """``wheelchair-assist ros-sim``: run one episode over ROS and print its report (exit 1 when no node
    answered). ``params_path`` is the node's parameter file, for its topics and joystick mapping;
    ``odom_drift`` (a seed) makes the odometry drift by :class:`OdometryDrift`'s model."""
    import rclpy

    from ..sim import load_scenario
    from .params import load_params

    world = load_scenario(scenario, data_dir=None if data_dir is None else Path(data_dir))
    if timeout is not None:
        world = world.with_trial_length(timeout)
    node_config = load_params(params_path).node
    args = ["wheelchair-assist", "--ros-args", *ros_args] if ros_args else None
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    bridge: SimBridge | None = None
    try:
        bridge = SimBridge(
            world,
            seed=seed,
            rate=rate,
            publish_people=people,
            joystick=joystick,
            topics=node_config.topics,
            joy=node_config.joy,
            cmd_vel_stamped=node_config.cmd_vel_stamped,
            world_frame=node_config.world_frame,
            base_frame=node_config.base_frame,
            odom_drift=None if odom_drift is None else OdometryDrift(),
            drift_seed=0 if odom_drift is None else odom_drift,
        )
        if not bridge.wait_for_node(wait):
            print(
                f"wheelchair-assist ros-sim: no node publishes {node_config.topics.cmd_vel} (and subscribes to "
                f"{node_config.topics.joy}) after {wait:g} s: start `wheelchair-assist ros` with the same "
                "ROS_DOMAIN_ID and namespace, with --ros-args -p use_sim_time:=true",
                file=sys.stderr,
            )
            return 1
        report = bridge.run()
    finally:
        if bridge is not None:
            bridge.close()
        rclpy.try_shutdown()
    print(report.render())
    if json_out is not None:
        out = Path(json_out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report.to_dict(), indent=2, sort_keys=True) + "\n", encoding="utf-8")
        print(f"wrote {json_out}")
    return 0


__all__ = ["SimBridge", "SimReport", "run_sim"]
