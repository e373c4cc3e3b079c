"""Perception on recorded data: the drivers behind ``wheelchair-assist eval legs|tracking|scanmatch|groups``.

Each ``eval_*`` function reads its files, runs the perception code and returns a JSON-ready report
(the keys the issue names, plus the counts behind them); each ``render_*`` gives the short table the
command prints. Topics, frames and thresholds are arguments whose defaults fit the files of
``../shared/data`` (see its README); any recording of the same format works.

- **legs**: leg detection on labelled bags (positives) and people-free bags. A bag the model was
  trained on (recognised by its SHA-256 in the model's metadata) is marked and left out of the
  pooled figures (the shipped model was trained on all of leg_tracker's bags: its figures are the
  leave-one-bag-out ones of ``train_legs cv``).
- **velocity**: tracked velocities and headings of simulated walkers seen by the simulator's laser.
- **localization**: a CARMEN log replayed with odometry made from its corrected poses by a stated,
  seeded drift model, alone and corrected by scan-to-map ICP against a map of the log (its trust
  thresholds cross-validated over blocks of the log: :mod:`.localization_cv`, ``eval localization-cv``).
- **tracking**: people tracks against hand-clicked positions of a followed person; a ground-truth
  position counts as found when a confirmed track is within ``radius`` at the scan it was clicked
  on (the latest scan before it in bag time). Identity switches are counted the CLEAR-MOT way: a
  person keeps its track while that track stays within ``radius``; a change of track is a switch.
  With ``odom_topic``, detections are put in the odometry frame before tracking and tracks are
  brought back into the frame of the ground truth (``gt_frame``).
- **scanmatch**: consecutive scans of a log with true poses (a log without them: pairs re-cast from
  its own scans), initial guess = truth + Gaussian noise (0.1 m, 0.1 m, 5 degrees by default, fixed
  seed); ours and, with ``peers``, KISS-ICP and small_gicp (points with z = 0) from the same guesses,
  taking turns on each pair.
- **groups**: "same group" between every two people present in a frame, against a group file,
  summed over frames (heading from velocity).
"""

from __future__ import annotations

import itertools
import json
import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ConfigError
from ..geometry import FloatArray, between, compose, inverse, transform_points, wrap_angle
from ..io.laserlogs import read_carmen, read_csm_log
from ..io.maps import read_map, write_map
from ..io.rosbag1 import open_bag, positions_from_msg, read_odometry, scan_from_msg
from ..io.scans import RawScan
from ..io.trajectories import DataFormatError, read_groups, read_trajectories
from ..perception.classifier import (
    HandTunedRule,
    LegClassifier,
    combined_classifier,
    geometry_classifier,
    motion_classifier,
)
from ..perception.classifier import load_classifier as read_classifier
from ..perception.config import (
    GridConfig,
    GroupConfig,
    IcpConfig,
    LegDetectorConfig,
    PerceptionConfig,
    TrackerConfig,
)
from ..perception.dataset import labelled_scans, match_points
from ..perception.groups import GroupDetector
from ..perception.icp import Reference, match_scans
from ..perception.legeval import LegScores
from ..perception.legs import LegDetector
from ..perception.localization import Localization, LocalizerConfig, MapLocalizer
from ..perception.mapping import build_grid, map_cells, map_reference
from ..perception.pipeline import PeoplePerception, rotate_vectors
from ..perception.scan import LaserScan
from ..perception.tracking import PeopleTracker
from ..sim.odometry import OdometryDrift
from ..social import Person

Report = dict[str, Any]


# --------------------------------------------------------------------------------------------------
# shared helpers


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """A plain-text table, first column left-aligned."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    return "\n".join([fmt.format(*header), fmt.format(*("-" * w for w in widths)), *(fmt.format(*r) for r in rows)])


def write_json(report: Report, path: str | Path | None) -> None:
    """Write ``report`` as indented JSON (parents created); nothing when ``path`` is None."""
    if path is None:
        return
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(report, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def load_classifier(spec: str) -> tuple[LegClassifier, str]:
    """``"combined"`` (the default: the shipped combined model), ``"model"`` (the shipped geometry-only
    one), ``"motion"`` (the shipped one with displacement features), ``"rule"`` (the hand-tuned rule)
    or a model file path."""
    if spec == "model":
        return geometry_classifier(), "model"
    if spec == "motion":
        return motion_classifier(), "motion"
    if spec == "combined":
        return combined_classifier(), "combined"
    if spec == "rule":
        return HandTunedRule(), "rule"
    return read_classifier(spec), str(spec)


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    except FileNotFoundError:
        raise DataFormatError(f"{path}: no such file") from None
    except OSError as exc:
        raise DataFormatError(f"{path}: cannot read: {exc}") from None
    return h.hexdigest()


# --------------------------------------------------------------------------------------------------
# legs


def eval_legs(
    bags: Sequence[str | Path],
    *,
    classifier: str = "combined",
    label_topic: str = "/leg_cluster_positions",
    scan_topics: Sequence[str] | None = None,
    radius: float = 0.15,
    cfg: LegDetectorConfig | None = None,
) -> Report:
    """Leg detection scores over every scan of ``bags`` (see the module docstring). A bag the model
    was trained on (recognised by its SHA-256 in the model's metadata) is marked ``trained_on``:
    its scores are training scores, and the pooled figures leave it out (``python -m
    wheelchair_assist.perception.train_legs cv`` gives the cross-validated ones)."""
    clf, name = load_classifier(classifier)
    det = LegDetector(LegDetectorConfig() if cfg is None else cfg, clf)
    trained_on = {s.get("sha256") for s in getattr(clf, "metadata", {}).get("sources", [])}
    scores = LegScores()
    per_bag = []
    for bag_path in bags:
        p = Path(bag_path)
        seen = _sha256(p) in trained_on
        bag_scores = LegScores()
        with open_bag(p) as bag:
            for s in labelled_scans(bag, scan_topics, label_topic):
                d = det.detect(s.scan)
                if s.positive:
                    bag_scores.add_positive(d, s, radius, det.cfg.pair_distance)
                else:
                    bag_scores.add_negative(d)
        if not seen:
            scores.add(bag_scores)
        per_bag.append({"bag": str(p), "trained_on": seen, **bag_scores.as_dict()})
    return {
        "command": "legs",
        "classifier": name,
        "leg_threshold": det.leg_threshold,
        "person_threshold": det.person_threshold,
        "single_leg_threshold": det.single_leg_threshold,
        "radius_m": radius,
        **scores.as_dict(),
        "bags": per_bag,
    }


def render_legs(r: Report) -> str:
    def row(name: str, s: Report) -> list[str]:
        n = str(s["positive_scans"] + s["negative_scans"])
        pos = [f"{s[k]:.3f}" if s["positive_scans"] else "-" for k in ("precision", "recall", "f1")]
        neg = f"{s['false_people_per_scan']:.3f}" if s["negative_scans"] else "-"
        return [name, n, *pos, neg]

    rows = [row(Path(b["bag"]).name + (" (trained on)" if b["trained_on"] else ""), b) for b in r["bags"]]
    rows.append(row("all not trained on", r))
    head = (
        f"legs ({r['classifier']}, leg threshold {r['leg_threshold']:.2f}, person {r['person_threshold']:.2f}, "
        f"lone leg {r['single_leg_threshold']:.2f}; found within {r['radius_m']} m)"
    )
    return head + "\n" + table(rows, ["bag", "scans", "precision", "recall", "F1", "false people/scan"])


# --------------------------------------------------------------------------------------------------
# tracking


def _interp_poses(t_query: FloatArray, t: FloatArray, poses: FloatArray) -> FloatArray:
    """Poses ``(K, 3)`` at ``t_query (K,)`` by linear interpolation (heading unwrapped), clamped at the ends."""
    th = np.unwrap(poses[:, 2])
    out = np.stack(
        [np.interp(t_query, t, poses[:, 0]), np.interp(t_query, t, poses[:, 1]), np.interp(t_query, t, th)], axis=-1
    )
    out[:, 2] = wrap_angle(out[:, 2])
    return out


def eval_tracking(
    bag_path: str | Path,
    *,
    scan_topic: str = "/scan_base2",
    gt_topic: str = "/ground_truth_people_tracks",
    odom_topic: str | None = None,
    odom_child_frame: str | None = None,
    gt_frame: str = "sensor",
    sensor_pose: Sequence[float] = (0.0, 0.0, 0.0),
    radius: float = 0.35,
    classifier: str = "combined",
    max_seconds: float | None = None,
    detector_cfg: LegDetectorConfig | None = None,
    tracker_cfg: TrackerConfig | None = None,
) -> Report:
    """People tracking against ground-truth positions (see the module docstring).

    ``gt_frame``: ``"sensor"`` when the ground truth is in the scan's frame (the leg_tracker
    benchmarks), ``"fixed"`` when it is in the odometry frame (needs ``odom_topic``).
    ``sensor_pose`` is the laser's pose on the robot (x, y, theta), used with odometry.
    ``max_seconds`` limits the run to the first seconds of the recording (for quick checks).
    """
    if gt_frame not in ("sensor", "fixed"):
        raise ConfigError(f"gt_frame must be sensor or fixed, got {gt_frame!r}", "gt_frame")
    if gt_frame == "fixed" and odom_topic is None:
        raise ConfigError("--gt-frame fixed needs an odometry topic (--odom-topic)", "gt_frame")
    clf, name = load_classifier(classifier)
    det = LegDetector(LegDetectorConfig() if detector_cfg is None else detector_cfg, clf)
    tracker = PeopleTracker(TrackerConfig() if tracker_cfg is None else tracker_cfg)
    mount = np.asarray(sensor_pose, dtype=float).reshape(3)
    scan_t: list[float] = []
    scan_tracks: list[list[tuple[int, float, float]]] = []
    sensor_poses: list[FloatArray] = []
    gts: list[tuple[float, int, float, float]] = []
    proc = 0.0
    wall0 = time.perf_counter()
    with open_bag(bag_path) as bag:
        bag.require_topic(scan_topic)
        bag.require_topic(gt_topic)
        odom = read_odometry(bag, odom_topic, odom_child_frame) if odom_topic else None
        stop = None if max_seconds is None else bag.start_time + max_seconds
        for topic, t, msg in bag.messages([scan_topic, gt_topic], stop=stop):
            if topic == gt_topic:
                _, ids, xy = positions_from_msg(msg)
                gts += [(t, i, float(q[0]), float(q[1])) for i, q in zip(ids, xy, strict=True)]
                continue
            t0 = time.perf_counter()
            scan = LaserScan.from_raw(scan_from_msg(msg, t))
            pose = np.zeros(3) if odom is None else compose(_interp_poses(np.array([t]), *odom)[0], mount)
            use_pose = odom is not None and det.cfg.motion.ego_motion == "pose"
            d = det.detect(scan, pose if use_pose else None)
            xy, confidence, start = d.candidates()
            axes = d.candidate_axes()
            if odom is not None:
                xy = transform_points(pose, xy)
                axes = rotate_vectors(float(pose[2]), axes)
            tracks = tracker.update(t, xy, confidence, start, axes, pose[:2])
            proc += time.perf_counter() - t0
            scan_t.append(t)
            sensor_poses.append(pose)
            scan_tracks.append([(tr.id, tr.x, tr.y) for tr in tracks if tr.confirmed])
    wall = time.perf_counter() - wall0
    if not scan_t:
        raise DataFormatError(f"{bag_path}: no scans on {scan_topic}")
    if not gts:
        raise DataFormatError(f"{bag_path}: no ground-truth positions on {gt_topic}")
    st = np.array(scan_t)
    found = 0
    switches: dict[int, int] = {}
    current: dict[int, int] = {}
    for t, pid, gx, gy in gts:
        k = int(np.searchsorted(st, t, side="right")) - 1
        if k < 0:
            continue
        cand = scan_tracks[k]
        if odom is not None and gt_frame == "sensor" and cand:
            local = transform_points(inverse(sensor_poses[k]), np.array([[c[1], c[2]] for c in cand]))
            cand = [(c[0], float(q[0]), float(q[1])) for c, q in zip(cand, local, strict=True)]
        dist = {i: math.hypot(x - gx, y - gy) for i, x, y in cand}
        prev = current.get(pid)
        if prev is not None and dist.get(prev, math.inf) <= radius:
            found += 1
            continue
        near = [(dd, i) for i, dd in dist.items() if dd <= radius]
        if near:
            found += 1
            _, i = min(near)
            if prev is not None and i != prev:
                switches[pid] = switches.get(pid, 0) + 1
            current[pid] = i
    duration = float(st[-1] - st[0])
    return {
        "command": "tracking",
        "classifier": name,
        "recall": found / len(gts),
        "id_switches": int(sum(switches.values())),
        "realtime_factor": duration / proc if proc > 0 else math.inf,
        "realtime_factor_with_io": duration / wall if wall > 0 else math.inf,
        "ground_truth_positions": len(gts),
        "found": found,
        "switches_per_person": {str(k): v for k, v in sorted(switches.items())},
        "scans": len(scan_t),
        "duration_s": duration,
        "radius_m": radius,
        "frame": "odometry" if odom is not None else "sensor",
        "ms_per_scan": 1000.0 * proc / len(scan_t),
        "ego_motion": det.motion_report(),
    }


def render_tracking(r: Report) -> str:
    rows = [
        [f"recall (truth within {r['radius_m']:.2f} m of a confirmed track)", f"{r['recall']:.3f}"],
        ["identity switches", str(r["id_switches"])],
        ["real-time factor (perception only)", f"{r['realtime_factor']:.1f}"],
        ["real-time factor (with bag decoding)", f"{r['realtime_factor_with_io']:.1f}"],
        ["ms per scan", f"{r['ms_per_scan']:.2f}"],
        ["ground-truth positions / scans", f"{r['ground_truth_positions']} / {r['scans']}"],
    ]
    ego = r.get("ego_motion")
    if ego:
        rows.append(["ego-motion scan matches failed / made", f"{ego['failed_matches']} / {ego['matches']}"])
    return f"tracking ({r['classifier']}, tracks in the {r['frame']} frame)\n" + table(rows, ["measure", "value"])


# --------------------------------------------------------------------------------------------------
# scan matching


def read_scan_log(path: str | Path, *, fov_deg: float = 180.0, no_return_range: float = 50.0) -> list[RawScan]:
    """The scans of a CARMEN log or a csm JSON log (told apart by the first character)."""
    p = Path(path)
    import gzip

    opener = gzip.open if p.suffix == ".gz" else open
    try:
        with opener(p, "rt", encoding="utf-8") as fh:
            head = fh.read(256).lstrip()
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"{p}: cannot read: {exc}") from None
    if head.startswith("{"):
        return read_csm_log(p)
    return read_carmen(p, fov_deg=fov_deg, no_return_range=no_return_range)


def _to_matrix(pose: FloatArray) -> FloatArray:
    m = np.eye(4)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = pose[:2]
    return m


def _from_matrix(m: FloatArray) -> FloatArray:
    return np.array([m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])])


Matcher = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]


def _ours(cfg: IcpConfig) -> Matcher:
    def run(ref: FloatArray, cur: FloatArray, guess: FloatArray) -> FloatArray:
        return match_scans(Reference.from_scan_points(ref, cfg.line_max_gap), cur, guess, cfg).pose

    return run


def _kiss_icp() -> Matcher:
    from kiss_icp.mapping import VoxelHashMap
    from kiss_icp.registration import Registration

    reg = Registration(max_num_iterations=500, convergence_criterion=1e-4, max_num_threads=1)
    # KISS-ICP's rule: correspondences within 3 sigma, robust kernel sigma / 3; sigma = 0.2 m and
    # 0.25 m voxels were the best of the 12 settings tried on the ACES log (docs/decisions.md)
    sigma = 0.2

    def run(ref: FloatArray, cur: FloatArray, guess: FloatArray) -> FloatArray:
        vmap = VoxelHashMap(voxel_size=0.25, max_distance=100.0, max_points_per_voxel=20)
        vmap.add_points(np.c_[ref, np.zeros(ref.shape[0])])
        m = reg.align_points_to_map(np.c_[cur, np.zeros(cur.shape[0])], vmap, _to_matrix(guess), 3 * sigma, sigma / 3)
        return _from_matrix(np.asarray(m))

    return run


def _small_gicp() -> Matcher:
    import small_gicp

    def run(ref: FloatArray, cur: FloatArray, guess: FloatArray) -> FloatArray:
        res = small_gicp.align(
            np.c_[ref, np.zeros(ref.shape[0])],
            np.c_[cur, np.zeros(cur.shape[0])],
            _to_matrix(guess),
            registration_type="GICP",
            downsampling_resolution=0.05,
            max_correspondence_distance=0.5,  # the best of the 27 settings tried (docs/decisions.md)
            num_threads=1,
        )
        return _from_matrix(np.asarray(res.T_target_source))

    return run


def _score(errors: FloatArray, seconds: float, trans_ok: float, rot_ok_deg: float) -> Report:
    et, er = errors[:, 0], np.degrees(errors[:, 1])
    return {
        "median_trans_m": float(np.median(et)),
        "median_rot_deg": float(np.median(er)),
        "success_rate": float(np.mean((et < trans_ok) & (er < rot_ok_deg))),
        "ms_per_pair": 1000.0 * seconds / errors.shape[0],
        "p90_trans_m": float(np.percentile(et, 90)),
        "p90_rot_deg": float(np.percentile(er, 90)),
    }


#: A log without true poses is measured in a unit giving its ranges this median (m; ACES's is 2.31 m).
RECAST_MEDIAN_RANGE = 2.31


def recast_pairs(
    scans: Sequence[LaserScan], per_scan: int, rng: np.random.Generator, gap: float = 0.3, range_noise: float = 0.01
) -> tuple[list[FloatArray], list[FloatArray], list[FloatArray]]:
    """Pairs with a known relative pose made from real scans (for a log without true poses): each
    scan's consecutive points closer than ``gap`` (m) are joined into an outline, which the same
    beams see again from ``per_scan`` poses offset by N(0, 0.2 m) in x and y and N(0, 5 deg) in
    heading, with Gaussian range noise ``range_noise`` (m). Returns the reference points, the
    re-cast points and the true pose of the second in the first's frame, per pair."""
    from ..sim.laser import ray_segments

    refs, curs, truth = [], [], []
    for s in scans:
        p = s.points()
        seg = np.concatenate([p[:-1], p[1:]], axis=1)
        seg = seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) <= gap]
        for _ in range(per_scan):
            pose = rng.normal(0.0, 1.0, 3) * np.array([0.2, 0.2, math.radians(5.0)])
            world = pose[2] + s.angles
            r = ray_segments(pose[:2], np.stack([np.cos(world), np.sin(world)], axis=1), seg)
            r = r + rng.normal(0.0, range_noise, r.size)
            ok = np.isfinite(r) & (r > s.range_min) & (r < s.range_max)
            refs.append(p)
            curs.append(np.stack([r[ok] * np.cos(s.angles[ok]), r[ok] * np.sin(s.angles[ok])], axis=1))
            truth.append(pose)
    return refs, curs, truth


def eval_scanmatch(
    log_path: str | Path,
    *,
    peers: bool = False,
    seed: int = 0,
    noise: tuple[float, float, float] = (0.1, 0.1, math.radians(5.0)),
    success: tuple[float, float] = (0.05, 1.0),
    fov_deg: float = 180.0,
    no_return_range: float = 50.0,
    recast: int = 25,
    cfg: IcpConfig | None = None,
) -> Report:
    """Scan matching of consecutive scans against their true relative poses (module docstring).

    ``noise`` is the standard deviation of the guess error in x, y (m) and heading (rad);
    ``success`` the translation (m) and rotation (deg) bounds of a successful match. A log without
    true poses is scored on ``recast`` pairs per scan made from its own scans (:func:`recast_pairs`).
    """
    c = IcpConfig() if cfg is None else cfg
    raws = read_scan_log(log_path, fov_deg=fov_deg, no_return_range=no_return_range)
    scans = [LaserScan.from_raw(r) for r in raws]
    rng = np.random.default_rng(seed)
    if all(r.pose is not None and np.isfinite(r.pose).all() for r in raws):
        pts = [s.points() for s in scans]
        refs, curs = pts[:-1], pts[1:]
        truth = [between(np.asarray(a.pose), np.asarray(b.pose)) for a, b in itertools.pairwise(raws)]
        pairs = "consecutive scans, SLAM-corrected poses as truth"
    else:
        if recast < 1:
            raise DataFormatError(f"{log_path}: no true poses (score it on re-cast pairs: recast >= 1)")
        # every method's settings are in metres for rooms like ACES's: a log of another size is
        # measured in a unit that gives it ACES's median range
        scale = RECAST_MEDIAN_RANGE / float(np.median(np.concatenate([sc.ranges for sc in scans])))
        scans = [replace(sc, ranges=sc.ranges * scale, range_max=sc.range_max * scale) for sc in scans]
        refs, curs, truth = recast_pairs(scans, recast, rng)
        pairs = f"{recast} re-cast pairs per scan (no true poses in the log), lengths x{scale:.3g}"
    if not truth:
        raise DataFormatError(f"{log_path}: needs at least two scans")
    guesses = [tr + rng.normal(0.0, 1.0, 3) * np.asarray(noise) for tr in truth]
    methods: dict[str, Matcher] = {"ours": _ours(c)}
    if peers:
        methods["kiss-icp"] = _kiss_icp()
        methods["small-gicp"] = _small_gicp()
    # the methods take turns on each pair (in a rotating order), so that a change of the machine's
    # load weighs on all of them alike
    names = list(methods)
    seconds = dict.fromkeys(names, 0.0)
    est: dict[str, list[FloatArray]] = {n: [] for n in names}
    for k in range(len(truth)):
        for j in range(len(names)):
            name = names[(k + j) % len(names)]
            t0 = time.perf_counter()
            est[name].append(methods[name](refs[k], curs[k], guesses[k]))
            seconds[name] += time.perf_counter() - t0
    results: dict[str, Report] = {}
    for name in names:
        errs = np.zeros((len(truth), 2))
        for k, e in enumerate(est[name]):
            d = between(truth[k], e)
            errs[k] = math.hypot(d[0], d[1]), abs(wrap_angle(float(d[2])))
        results[name] = _score(errs, seconds[name], success[0], success[1])
    guess_err = np.array(
        [[math.hypot(*between(t, g)[:2]), abs(float(between(t, g)[2]))] for g, t in zip(guesses, truth, strict=True)]
    )
    return {
        "command": "scanmatch",
        "log": str(log_path),
        "pairs": len(truth),
        "pair_source": pairs,
        "points_per_scan": float(np.mean([q.shape[0] for q in curs])),
        "seed": seed,
        "noise": {"x_m": noise[0], "y_m": noise[1], "theta_deg": math.degrees(noise[2])},
        "success_bounds": {"trans_m": success[0], "rot_deg": success[1]},
        "initial_guess": _score(guess_err, 0.0, success[0], success[1]),
        "ours": results["ours"],
        "peers": {k: v for k, v in results.items() if k != "ours"},
    }


def render_scanmatch(r: Report) -> str:
    rows = []
    for name, s in [("initial guess", r["initial_guess"]), ("ours", r["ours"]), *r["peers"].items()]:
        ms = "-" if name == "initial guess" else f"{s['ms_per_pair']:.2f}"
        rows.append([name, f"{100 * s['median_trans_m']:.2f}", f"{s['median_rot_deg']:.3f}"])
        rows[-1] += [f"{100 * s['success_rate']:.1f}", ms]
    b = r["success_bounds"]
    ok = f"success: < {100 * b['trans_m']:.0f} cm and < {b['rot_deg']} deg"
    head = f"scan matching, {r['pairs']} pairs: {r['pair_source']} ({ok})"
    return head + "\n" + table(rows, ["method", "median cm", "median deg", "success %", "ms/pair"])


# --------------------------------------------------------------------------------------------------
# velocities on simulated walkers


def _walkers(
    rng: np.random.Generator, walkers: int, standing: int, box: tuple[float, float, float, float]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Start positions ``(P, 2)``, velocities ``(P, 2)`` and headings ``(P,)``: walkers at 0.5-1.3
    m/s in random directions, then people standing, every two at least 0.8 m apart."""
    x0, y0, x1, y1 = box
    pos: list[FloatArray] = []
    while len(pos) < walkers + standing:
        q = rng.uniform([x0 + 0.3, y0 + 0.3], [x1 - 0.3, y1 - 0.3])
        if all(math.hypot(*(q - o)) >= 0.8 for o in pos):
            pos.append(q)
    heading = rng.uniform(-math.pi, math.pi, walkers + standing)
    speed = np.concatenate([rng.uniform(0.5, 1.3, walkers), np.zeros(standing)])
    vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    return np.array(pos), vel, heading


def eval_velocity(
    *,
    seconds: float = 60.0,
    walkers: int = 4,
    standing: int = 2,
    seed: int = 0,
    classifier: str = "combined",
    cfg: PerceptionConfig | None = None,
    radius: float = 0.5,
) -> Report:
    """Tracked velocities and headings against the truth on the simulator's laser (URG-04LX model:
    683 beams over 240 degrees, 5.6 m, 1 cm noise, 10 Hz) from a still chair in a 12 x 8 m room:
    ``walkers`` people walking straight at 0.5-1.3 m/s and turning back at the edges of the area the
    laser covers, ``standing`` people standing in random directions (seeded). A true person is
    matched to the nearest confirmed track within ``radius`` m at each scan (one to one)."""
    from ..sim.config import LaserConfig
    from ..sim.laser import Laser

    clf, name = load_classifier(classifier)
    perception = PeoplePerception(cfg, clf)
    laser = Laser(LaserConfig())
    rng = np.random.default_rng(seed)
    walls = np.array(
        [[-1.0, -4.0, 11.0, -4.0], [11.0, -4.0, 11.0, 4.0], [11.0, 4.0, -1.0, 4.0], [-1.0, 4.0, -1.0, -4.0]]
    )
    box = (0.8, -2.8, 5.0, 2.8)
    pos, vel, heading = _walkers(rng, walkers, standing, box)
    chair = np.zeros(3)
    dt = 1.0 / laser.config.rate_hz
    verr: list[float] = []
    vstd: list[float] = []
    herr_walk: list[float] = []
    herr_stand: list[float] = []
    axis_stand: list[float] = []
    seen = total = false_tracks = 0
    seen_standing = total_standing = 0
    steps = round(seconds / dt)
    proc = 0.0
    for k in range(steps):
        t = k * dt
        # walkers turn back at the edges of the box (a reflection keeps them in view)
        nxt = pos + vel * dt
        out_x = (nxt[:, 0] < box[0]) | (nxt[:, 0] > box[2])
        out_y = (nxt[:, 1] < box[1]) | (nxt[:, 1] > box[3])
        vel[out_x, 0] *= -1.0
        vel[out_y, 1] *= -1.0
        moving = np.hypot(vel[:, 0], vel[:, 1]) > 0.0
        heading[moving] = np.arctan2(vel[moving, 1], vel[moving, 0])
        pos = pos + vel * dt
        ranges = laser.scan(chair, walls, pos, heading, rng)
        scan = LaserScan.from_ranges(ranges, laser.angles, laser.config.min_range, laser.config.max_range, stamp=t)
        t0 = time.perf_counter()
        perception.update(scan, chair, t)
        proc += time.perf_counter() - t0
        tracks = perception.tracker.tracks(confirmed_only=True)
        txy = np.array([[tr.x, tr.y] for tr in tracks]).reshape(-1, 2)
        ti, pi = match_points(txy, pos, radius)
        total += pos.shape[0]
        seen += int(pi.size)
        total_standing += int((~moving).sum())
        seen_standing += int((~moving[pi]).sum())
        false_tracks += len(tracks) - int(ti.size)
        for a, b in zip(ti, pi, strict=True):
            tr = tracks[int(a)]
            verr.append(math.hypot(tr.vx - vel[b, 0], tr.vy - vel[b, 1]))
            vstd.append(tr.velocity_std)
            if tr.heading_known:
                e = abs(float(wrap_angle(tr.heading - heading[b])))
                (herr_walk if moving[b] else herr_stand).append(e)
                if not moving[b]:
                    axis_stand.append(min(e, math.pi - e))

    def pct(v: list[float], q: float, deg: bool = False) -> float:
        if not v:
            return math.nan
        x = float(np.percentile(v, q))
        return math.degrees(x) if deg else x

    return {
        "command": "velocity",
        "classifier": name,
        "seed": seed,
        "seconds": seconds,
        "walkers": walkers,
        "standing": standing,
        "found": seen / total if total else 0.0,
        "found_walking": (seen - seen_standing) / (total - total_standing) if total > total_standing else 0.0,
        "found_standing": seen_standing / total_standing if total_standing else 0.0,
        "false_tracks_per_scan": false_tracks / steps if steps else 0.0,
        "velocity_error_median_mps": pct(verr, 50),
        "velocity_error_p90_mps": pct(verr, 90),
        "velocity_std_median_mps": pct(vstd, 50),
        "heading_error_walking_median_deg": pct(herr_walk, 50, True),
        "heading_error_walking_p90_deg": pct(herr_walk, 90, True),
        "heading_error_standing_median_deg": pct(herr_stand, 50, True),
        "heading_error_standing_p90_deg": pct(herr_stand, 90, True),
        "facing_line_error_standing_median_deg": pct(axis_stand, 50, True),
        "facing_line_error_standing_p90_deg": pct(axis_stand, 90, True),
        "standing_heading_known": len(herr_stand),
        "matched": len(verr),
        "ms_per_scan": 1000.0 * proc / max(steps, 1),
    }


#: The gaps (m) between a standing person and the wall behind them that ``eval walls`` tries
#: (``inf``: no wall within the laser's range).
WALL_GAPS: tuple[float, ...] = (0.3, 0.5, 1.0, 1.5, 2.0, 3.0, math.inf)


def eval_walls(
    *,
    distance: float = 2.5,
    gaps: Sequence[float] = WALL_GAPS,
    scans: int = 60,
    seed: int = 0,
    classifier: str = "combined",
    cfg: PerceptionConfig | None = None,
) -> Report:
    """People in front of walls: a person standing ``distance`` m in front of a still laser (the
    simulator's URG-04LX model) with a wall ``gap`` m behind them, for each of ``gaps``; ``scans``
    scans each, the person facing a random way in each (seeded). Per gap: the share of scans in which
    the detector finds the person (a person within 0.3 m of the truth) and the median leg probability
    of the clusters within 0.25 m of them. The labelled bags' people walk in open space, so this is what
    their cross-validation cannot show."""
    from ..sim.config import LaserConfig
    from ..sim.laser import Laser

    laser = Laser(LaserConfig())
    if not 0.5 <= distance <= laser.config.max_range - 0.5:
        raise DataFormatError(f"walls: the person's distance must be in [0.5, {laser.config.max_range - 0.5:g}] m")
    if scans < 1 or seed < 0 or not all(g > 0.0 for g in gaps):
        raise DataFormatError("walls: scans must be >= 1, the seed >= 0 and every gap > 0 m")
    clf, name = load_classifier(classifier)
    pc = PerceptionConfig() if cfg is None else cfg
    truth = np.array([[distance, 0.0]])
    rows = []
    for i, gap in enumerate(gaps):
        detector = LegDetector(pc.legs, clf)
        rng = np.random.default_rng([seed, i])
        walls = np.zeros((0, 4)) if not math.isfinite(gap) else np.array([[distance + gap, -6.0, distance + gap, 6.0]])
        found, probs = 0, []
        for k in range(scans):
            heading = np.array([rng.uniform(-math.pi, math.pi)])
            r = laser.scan(np.zeros(3), walls, truth, heading, rng)
            scan = LaserScan.from_ranges(r, laser.angles, laser.config.min_range, laser.config.max_range, stamp=0.1 * k)
            det = detector.detect(scan)
            near = np.hypot(*(det.clusters.centroids - truth[0]).T) < 0.25
            probs.extend(det.probability[near].tolist())
            found += int((np.hypot(*(det.people_xy - truth[0]).T) < 0.3).any())
        rows.append(
            {
                "gap_m": gap if math.isfinite(gap) else None,
                "found": found / scans,
                "leg_probability_median": float(np.median(probs)) if probs else math.nan,
            }
        )
    return {"command": "walls", "classifier": name, "distance_m": distance, "scans": scans, "seed": seed, "gaps": rows}


def render_walls(r: Report) -> str:
    rows = [
        [
            "none in range" if g["gap_m"] is None else f"{g['gap_m']:g} m",
            f"{g['found']:.2f}",
            f"{g['leg_probability_median']:.2f}",
        ]
        for g in r["gaps"]
    ]
    head = (
        f"a person standing {r['distance_m']:g} m from a still laser, a wall behind them ({r['classifier']}; "
        f"{r['scans']} scans per gap, seed {r['seed']})"
    )
    header = ["wall behind the person", "scans with the person found", "median leg probability"]
    return head + "\n" + table(rows, header)


def render_velocity(r: Report) -> str:
    rows = [
        ["people found (truth within 0.5 m of a confirmed track)", f"{r['found']:.3f}"],
        ["  of them walking / standing", f"{r['found_walking']:.3f} / {r['found_standing']:.3f}"],
        ["false tracks per scan", f"{r['false_tracks_per_scan']:.3f}"],
        [
            "velocity error median / p90 (m/s)",
            f"{r['velocity_error_median_mps']:.3f} / {r['velocity_error_p90_mps']:.3f}",
        ],
        ["velocity std the tracker reports, median (m/s)", f"{r['velocity_std_median_mps']:.3f}"],
        [
            "heading error, walking: median / p90 (deg)",
            f"{r['heading_error_walking_median_deg']:.1f} / {r['heading_error_walking_p90_deg']:.1f}",
        ],
        [
            "heading error, standing (from the legs): median / p90 (deg)",
            f"{r['heading_error_standing_median_deg']:.1f} / {r['heading_error_standing_p90_deg']:.1f}",
        ],
        [
            "the same modulo 180 deg (the line the person faces along)",
            f"{r['facing_line_error_standing_median_deg']:.1f} / {r['facing_line_error_standing_p90_deg']:.1f}",
        ],
        ["ms per scan", f"{r['ms_per_scan']:.2f}"],
    ]
    head = (
        f"tracked velocities ({r['classifier']}): {r['walkers']} walking and {r['standing']} standing, "
        f"{r['seconds']:g} s of the simulator's laser, seed {r['seed']}"
    )
    return head + "\n" + table(rows, ["measure", "value"])


# --------------------------------------------------------------------------------------------------
# maps and localisation


def carmen_scans(
    path: str | Path, *, fov_deg: float = 180.0, no_return_range: float = 50.0
) -> tuple[list[LaserScan], FloatArray]:
    """The scans of a CARMEN log and their corrected poses ``(S, 3)`` (the laser's, on each line)."""
    raws = read_carmen(path, fov_deg=fov_deg, no_return_range=no_return_range)
    poses = np.array([np.asarray(r.pose, dtype=float) for r in raws])
    if not np.isfinite(poses).all():
        raise DataFormatError(f"{path}: a scan without a finite corrected pose")
    return [LaserScan.from_raw(r) for r in raws], poses


def build_map(
    log_path: str | Path,
    out: str | Path,
    *,
    cfg: GridConfig | None = None,
    image_format: str = "pgm",
    fov_deg: float = 180.0,
    no_return_range: float = 50.0,
) -> Report:
    """``wheelchair-assist map``: an occupancy grid from a CARMEN log's scans at their corrected
    poses, written as a map_server YAML file and image."""
    scans, poses = carmen_scans(log_path, fov_deg=fov_deg, no_return_range=no_return_range)
    grid = build_grid(scans, poses, cfg)
    occupied, free = map_cells(grid)
    image = write_map(out, occupied, free, grid.resolution, grid.origin, image_format)
    return {
        "command": "map",
        "log": str(log_path),
        "yaml": str(out),
        "image": str(image),
        "scans": len(scans),
        "resolution_m": grid.resolution,
        "size_cells": list(grid.shape),
        "origin": [float(grid.origin[0]), float(grid.origin[1])],
        "occupied_cells": int(occupied.sum()),
        "free_cells": int(free.sum()),
    }


def render_map(r: Report) -> str:
    h, w = r["size_cells"]
    return (
        f"map of {r['scans']} scans: {w} x {h} cells of {r['resolution_m']} m, "
        f"{r['occupied_cells']} occupied, {r['free_cells']} free\nwrote {r['yaml']} and {r['image']}"
    )


def trajectory_errors(est: FloatArray, truth: FloatArray) -> Report:
    """ATE (position error of each pose) and RPE (error of each step's relative motion) of ``est``
    against ``truth``, both ``(S, 3)`` in the same frame (no alignment: both start together)."""
    e = np.hypot(est[:, 0] - truth[:, 0], est[:, 1] - truth[:, 1])
    eh = np.abs(wrap_angle(est[:, 2] - truth[:, 2]))
    rel = [between(between(truth[k], truth[k + 1]), between(est[k], est[k + 1])) for k in range(len(est) - 1)]
    rt = np.array([math.hypot(r[0], r[1]) for r in rel]) if rel else np.zeros(0)
    rr = np.array([abs(wrap_angle(float(r[2]))) for r in rel]) if rel else np.zeros(0)
    return {
        "ate_rmse_m": float(np.sqrt(np.mean(e**2))),
        "ate_median_m": float(np.median(e)),
        "ate_max_m": float(e.max()),
        "heading_rmse_deg": float(np.degrees(np.sqrt(np.mean(eh**2)))),
        "rpe_trans_rmse_m": float(np.sqrt(np.mean(rt**2))) if rt.size else 0.0,
        "rpe_rot_rmse_deg": float(np.degrees(np.sqrt(np.mean(rr**2)))) if rr.size else 0.0,
    }


def replay_localization(
    localizer: MapLocalizer, scans: Sequence[LaserScan], odom: FloatArray, start: FloatArray
) -> tuple[FloatArray, list[Localization]]:
    """The estimated poses ``(S, 3)`` of a replay of ``scans`` taken at odometry poses ``odom (S, 3)``,
    the first at ``start (3,)`` (known: not matched), each later one localised by ``localizer`` (its
    correction carried from scan to scan), and the outcome of each of those ``S - 1`` scans."""
    if len(scans) != odom.shape[0]:
        raise ValueError(f"got {len(scans)} scans but {odom.shape[0]} odometry poses")
    est = np.zeros((len(scans), 3))
    est[0] = np.asarray(start, dtype=float).reshape(3)
    outcomes = []
    for k in range(1, len(scans)):
        out = localizer.update(scans[k], odom[k])
        est[k] = out.pose
        outcomes.append(out)
    return est, outcomes


def eval_localization(
    log_path: str | Path,
    map_path: str | Path,
    *,
    seed: int = 0,
    drift: OdometryDrift | None = None,
    cfg: LocalizerConfig | None = None,
    icp: IcpConfig | None = None,
    fov_deg: float = 180.0,
    no_return_range: float = 50.0,
) -> Report:
    """``wheelchair-assist eval localization``: the log replayed with odometry made from its
    corrected poses by ``drift`` (seeded), alone and corrected by scan-to-map ICP against the map."""
    dm = OdometryDrift() if drift is None else drift
    scans, truth = carmen_scans(log_path, fov_deg=fov_deg, no_return_range=no_return_range)
    odom = dm.odometry(truth, np.random.default_rng(seed))
    t0 = time.perf_counter()
    m = read_map(map_path)
    loc = MapLocalizer(map_reference(m), cfg, icp)
    t_ref = time.perf_counter() - t0
    t1 = time.perf_counter()
    est, outcomes = replay_localization(loc, scans, odom, truth[0])
    t_loc = time.perf_counter() - t1
    reasons: dict[str, int] = {}
    fitness = [out.fitness for out in outcomes]
    for out in outcomes:
        if not out.accepted:
            key = re.sub(r"-?\d+(\.\d+)?", "N", out.reason)
            reasons[key] = reasons.get(key, 0) + 1
    return {
        "command": "localization",
        "log": str(log_path),
        "map": str(map_path),
        "scans": len(scans),
        "seed": seed,
        "drift": asdict(dm),
        "odometry": trajectory_errors(odom, truth),
        "odometry_icp": trajectory_errors(est, truth),
        "matches_accepted": loc.matches,
        "fallbacks": loc.fallbacks,
        "fallback_reasons": reasons,
        "median_fitness": float(np.median(fitness)) if fitness else 0.0,
        "map_reference_s": t_ref,
        "ms_per_scan": 1000.0 * t_loc / max(len(scans) - 1, 1),
    }


def render_localization(r: Report) -> str:
    rows = []
    for name, key in (("odometry alone", "odometry"), ("odometry + ICP", "odometry_icp")):
        s = r[key]
        rows.append(
            [
                name,
                f"{s['ate_rmse_m']:.3f}",
                f"{s['ate_median_m']:.3f}",
                f"{s['ate_max_m']:.3f}",
                f"{s['heading_rmse_deg']:.2f}",
                f"{s['rpe_trans_rmse_m']:.3f}",
                f"{s['rpe_rot_rmse_deg']:.2f}",
            ]
        )
    d = r["drift"]
    head = (
        f"localisation, {r['scans']} scans (odometry: {d['trans_noise']} m/m and {d['rot_noise']} rad/rad noise, "
        f"{d['rot_noise_per_m']} rad/m, scale bias {d['scale_bias']}, heading bias {d['heading_bias']} rad/m, "
        f"seed {r['seed']})"
    )
    tail = (
        f"\nICP accepted {r['matches_accepted']}, fell back to odometry {r['fallbacks']} "
        f"({r['fallback_reasons'] or 'never'}); {r['ms_per_scan']:.2f} ms per scan"
    )
    return (
        head
        + "\n"
        + table(rows, ["method", "ATE RMSE m", "median m", "max m", "heading RMSE deg", "RPE m", "RPE deg"])
        + tail
    )


# --------------------------------------------------------------------------------------------------
# groups


def eval_groups(
    traj_path: str | Path,
    groups_path: str | Path,
    *,
    frame_period: float = 0.04,
    cfg: GroupConfig | None = None,
) -> Report:
    """Pairwise "same group" precision and recall over the frames of a trajectory file."""
    c = GroupConfig() if cfg is None else cfg
    ts = read_trajectories(traj_path, frame_period=frame_period)
    truth_groups = read_groups(groups_path)
    group_of: dict[int, int] = {}
    for k, g in enumerate(truth_groups):
        for i in g:
            group_of[i] = k
    det = GroupDetector(c)
    tp = fp = fn = 0
    frames = ts.frames()
    for t in frames:
        ids, pos, vel = ts.at(float(t))
        people = []
        for i, p, v in zip(ids, pos, vel, strict=True):
            moving = math.hypot(v[0], v[1]) >= c.walking_speed
            th = math.atan2(v[1], v[0]) if moving else 0.0
            people.append(Person(float(p[0]), float(p[1]), th, float(v[0]), float(v[1]), i, moving))
        pred: set[tuple[int, int]] = set()
        for grp in det.update(float(t), people):
            m = sorted(people[k].id for k in grp.members)
            pred |= {(a, b) for n, a in enumerate(m) for b in m[n + 1 :]}
        truth = {
            (a, b)
            for n, a in enumerate(sorted(ids))
            for b in sorted(ids)[n + 1 :]
            if a in group_of and group_of.get(b) == group_of[a]
        }
        tp += len(pred & truth)
        fp += len(pred - truth)
        fn += len(truth - pred)
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {
        "command": "groups",
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "frames": int(frames.size),
        "true_pairs": tp + fn,
        "predicted_pairs": tp + fp,
        "true_positives": tp,
        "memory_s": c.memory,
    }


def render_groups(r: Report) -> str:
    rows = [[str(r["frames"]), str(r["true_pairs"]), str(r["predicted_pairs"])]]
    rows[0] += [f"{r['precision']:.3f}", f"{r['recall']:.3f}", f"{r['f1']:.3f}"]
    return "groups (pairs of people in the same group, summed over frames)\n" + table(
        rows, ["frames", "true pairs", "predicted", "precision", "recall", "F1"]
    )


__all__ = [
    "OdometryDrift",
    "build_map",
    "carmen_scans",
    "eval_groups",
    "eval_legs",
    "eval_localization",
    "eval_scanmatch",
    "eval_tracking",
    "eval_velocity",
    "eval_walls",
    "load_classifier",
    "read_scan_log",
    "render_groups",
    "render_legs",
    "render_localization",
    "render_map",
    "render_scanmatch",
    "render_tracking",
    "render_velocity",
    "render_walls",
    "replay_localization",
    "table",
    "trajectory_errors",
    "write_json",
]
