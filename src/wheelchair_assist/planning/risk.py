"""Risk of a planner node: the probability that the chair's footprint at ``(x, y)`` at time ``t``
collides with something (DESIGN 6, paper IV-B).

Three kinds of risk, combined per node as ``1 - prod(1 - p)``:

- **static**: laser points and map walls. The chair is a disc (a polygon footprint uses its bounding
  disc, the conservative reading) inflated by ``obstacle_margin`` (room for tracking errors); obstacle
  positions carry Gaussian noise ``obstacle_sigma``, so with the gap ``g`` between the inflated disc and
  the nearest obstacle point ``p = Phi(-g / obstacle_sigma)`` (0.5 when touching).
- **people**: each person is a disc of ``person_radius`` whose centre at time ``t`` follows the
  constant-velocity prediction with isotropic Gaussian uncertainty ``sigma(t)``. The probability that
  the two discs overlap is exact: ``P(|X - c| <= R)`` for ``X ~ N(mu, sigma^2 I)``, a non-central
  chi-square CDF with 2 degrees of freedom.
- **social** (risk of disturbance): the social field ``f`` of the predicted people and groups, taken
  at the footprint's boundary facing each person (the nearest point and 45 degrees to either side,
  for the anisotropic personal space) or nearest each group centre, with the footprint inflated by
  ``social_margin`` for what lies between those points and between nodes. Inside a contour (``f >= tau_s``)
  the space is an obstacle with occupancy ``f``; outside it is a disturbance of weight
  ``social_weight * f``. This makes personal and interaction spaces obstacles, as the paper asks,
  while a path may pass near them at a small cost.

**Escaping a risky spot: no worse than where the chair is.** When the chair already is where the static
or social risk is high (touching a wall in the planner's noisy model, or inside someone's space), every
child would be as risky as the root and the chair could never be steered out. So a node's static and
social risks do not count where they are no worse than the root's (``p <= p_root``: out, or along the
same level), and count in full where they are worse: the chair may leave a wall or a person's space,
never go deeper into it. (Counting only the excess over the root's, as before, let an escape plan
deeper into a person's space by up to ``risk_max`` of what was left.) With a safe root (``p_root = 0``)
this is the plain risk.

**Cost.** Node risks are computed for a batch of nodes at once. Node-person pairs are kept only within
the reach where a person can carry any risk (5 sigma past contact, or 4 sigma of the personal space),
and with many people only those whose predicted path over the batch's horizons (a straight segment)
meets the batch's bounding box grown by that reach are paired at all, so the cost follows the people
near the nodes rather than everyone in the scene. The values are those of the all-pairs formulas, bit
for bit (the same operations in the same order; each node's product over its people in their order).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import chndtr, erfc

from ..config import PlannerConfig, SocialConfig
from ..geometry import FloatArray, Footprint, IntArray, point_segment_distances
from ..prediction import ConstantVelocityModel
from ..social import group_sigma
from .base import Scene


def sample_segments(segments: FloatArray, spacing: float) -> FloatArray:
    """Points ``(N, 2)`` every ``spacing`` m along segments ``(M, 4)``, end points included."""
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    if s.shape[0] == 0:
        return np.zeros((0, 2))
    lengths = np.hypot(s[:, 2] - s[:, 0], s[:, 3] - s[:, 1])
    counts = np.maximum(1, np.ceil(lengths / spacing).astype(int)) + 1
    seg_idx = np.repeat(np.arange(s.shape[0]), counts)
    starts = np.cumsum(counts) - counts
    frac = (np.arange(seg_idx.size) - starts[seg_idx]) / (counts[seg_idx] - 1)
    a, b = s[seg_idx, :2], s[seg_idx, 2:]
    return np.asarray(a + frac[:, None] * (b - a))


def disc_overlap_probability(distance: FloatArray, sigma: FloatArray, radius: float) -> FloatArray:
    """``P(|X| <= radius)`` for ``X ~ N(mu, sigma^2 I_2)`` with ``|mu| = distance``; broadcast."""
    sig = np.maximum(np.asarray(sigma, dtype=float), 1e-6)
    d = np.asarray(distance, dtype=float)
    return np.asarray(chndtr((radius / sig) ** 2, 2.0, (d / sig) ** 2))


# With more people than this, those far from all the nodes of a call are skipped first; node-person
# pairs are computed in chunks of at most this many (bounded memory).
_FEW_PEOPLE = 24
_CHUNK_PAIRS = 200_000

# erfc(x) is exactly 0 in floating point from x = 27 on: obstacle points farther than this many
# sqrt(2) obstacle_sigma beyond the inflated footprint give no risk.
_STATIC_REACH = 28.0

_FAN = np.radians([-45.0, 0.0, 45.0])
_FAN_COS, _FAN_SIN = np.cos(_FAN), np.sin(_FAN)


def no_worse_than_root(p: FloatArray, p_root: float) -> FloatArray:
    """Risks ``p`` as they count when the root's is ``p_root``: 0 where no worse (``p <= p_root``), else in
    full."""
    if p_root <= 0.0:
        return p
    return np.asarray(np.where(p <= p_root, 0.0, p))


class RiskModel:
    """Node risks for one planning cycle, built from the newest scene.

    ``points_near`` limits the map walls sampled into the obstacle index to those within that distance
    (m) of ``center`` (the chair), so the cost does not grow with the size of the map.
    """

    def __init__(
        self,
        scene: Scene,
        footprint: Footprint,
        cfg: PlannerConfig,
        social: SocialConfig,
        *,
        center: FloatArray | None = None,
        points_near: float = 20.0,
        root: tuple[float, float, float] | None = None,
    ) -> None:
        self.cfg = cfg
        self.social_cfg = social
        self.radius = footprint.bounding_radius
        segments = np.asarray(scene.segments, dtype=float).reshape(-1, 4)
        if center is not None and segments.shape[0]:
            near = point_segment_distances(np.asarray(center, dtype=float)[None, :2], segments)[0] <= points_near
            segments = segments[near]
        pts = np.concatenate(
            [np.asarray(scene.points, dtype=float).reshape(-1, 2), sample_segments(segments, cfg.grid_resolution)]
        )
        pts = pts[np.isfinite(pts).all(axis=1)]
        self._tree = cKDTree(pts) if pts.shape[0] else None
        self._n_points = pts.shape[0]
        self.prediction = ConstantVelocityModel(
            scene.social,
            scene.stamp,
            cfg.prediction_sigma0,
            cfg.prediction_sigma_rate,
            cfg.prediction_sigma_rate_standing,
            sigma_max=cfg.prediction_sigma_max,
        )
        self._rates = self.prediction.sigma_rates
        self._sigma0s = self.prediction.sigma0s
        sc = scene.social
        self._n_people = len(sc.people)
        self._n_groups = len(sc.groups)
        self._positions = sc.poses[:, :2]
        self._velocities = sc.velocities
        self._isotropic = sc.isotropic
        self._cos_h = np.cos(self.prediction.headings)
        self._sin_h = np.sin(self.prediction.headings)
        self._group_centers = sc.group_centers
        self._group_sigma = group_sigma(sc.group_radii) if self._n_groups else np.zeros(0)
        self._group_velocity = self.prediction.group_velocities
        self._stamp = scene.stamp
        self._social_reach = 4.0 * max(social.sigma_front, social.sigma_rear, social.sigma_side)
        self._reach_max = self._reach(cfg.prediction_sigma_max)
        self._static_bound = self.radius + cfg.obstacle_margin + _STATIC_REACH * cfg.obstacle_sigma * math.sqrt(2.0)
        self._static_root = 0.0
        self._social_root = 0.0
        if root is not None:
            xy = np.array([[root[0], root[1]]])
            self._static_root = float(self.static_risk(xy)[0])
            self._social_root = float(self.people_risk(xy, np.array([root[2]]))[1][0])

    # -- components -----------------------------------------------------------------------------------

    def static_risk(self, xy: FloatArray) -> FloatArray:
        """``(K,)`` collision probability with laser points and walls at positions ``(K, 2)``."""
        if self._tree is None:
            return np.zeros(xy.shape[0])
        # Points farther than _STATIC_REACH (plus the inflated radius) give exactly 0: the search stops there.
        d, _ = self._tree.query(xy, k=1, distance_upper_bound=self._static_bound)
        gap = d - self.radius - self.cfg.obstacle_margin
        return np.asarray(0.5 * erfc(gap / (self.cfg.obstacle_sigma * math.sqrt(2.0))))

    def people_risk(self, xy: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Collision ``(K,)`` and social ``(K,)`` risks with the predicted people and groups at times ``t``."""
        k = xy.shape[0]
        p_coll = np.zeros(k)
        f_max = np.zeros(k)
        tau = np.maximum(np.asarray(t, dtype=float) - self._stamp, 0.0)
        if self._n_people and k:
            kk, pp, rel, dist = self._people_pairs(xy, tau)
            if kk.size:
                p_coll = self._collision(kk, pp, tau, dist, k)
                self._personal_space(kk, pp, rel, dist, f_max)
        return np.asarray(p_coll), self._social_from(xy, tau, f_max)

    def social_risk(self, xy: FloatArray, t: FloatArray) -> FloatArray:
        """``(K,)`` the social risk of :meth:`people_risk` alone (its collision risk is not computed)."""
        f_max = np.zeros(xy.shape[0])
        tau = np.maximum(np.asarray(t, dtype=float) - self._stamp, 0.0)
        if self._n_people and xy.shape[0]:
            kk, pp, rel, dist = self._people_pairs(xy, tau)
            if kk.size:
                self._personal_space(kk, pp, rel, dist, f_max)
        return self._social_from(xy, tau, f_max)

    @property
    def static_root(self) -> float:
        """The static risk where the chair is (the root given; 0 without one)."""
        return self._static_root

    @property
    def social_root(self) -> float:
        """The social risk where the chair is (the root given; 0 without one)."""
        return self._social_root

    def _social_from(self, xy: FloatArray, tau: FloatArray, f_max: FloatArray) -> FloatArray:
        """The social risk ``(K,)`` from the personal spaces' field ``f_max (K,)`` and the groups' at ``tau``:
        the field where it is inside a contour (``f >= tau_s``), else ``social_weight`` times it."""
        if self._n_groups and xy.shape[0]:
            centers = self._group_centers[None, :, :] + tau[:, None, None] * self._group_velocity[None, :, :]
            rel_g = centers - xy[:, None, :]
            dist_g = np.hypot(rel_g[..., 0], rel_g[..., 1])
            gap = np.maximum(dist_g - self.radius - self.cfg.social_margin, 0.0)
            fg = np.exp(-(gap * gap) / (2.0 * self._group_sigma**2))
            f_max = np.maximum(f_max, fg.max(axis=1))
        return np.asarray(np.where(f_max >= self.social_cfg.tau_s, f_max, self.cfg.social_weight * f_max))

    def _collision(self, kk: IntArray, pp: IntArray, tau: FloatArray, dist: FloatArray, k: int) -> FloatArray:
        """``(k,)`` probability of touching any person, from the pairs ``(kk, pp)`` sorted by node then person
        at ``dist`` from the person's predicted position: ``1 - prod(1 - p)`` over each node's people (the
        pairs not given have ``p = 0``)."""
        cfg = self.cfg
        # prediction_sigma's formula, written out (tau >= 0 here): the same operations in the same order.
        s0 = self._sigma0s[pp]
        sigma = np.minimum(np.sqrt(s0 * s0 + (self._rates[pp] * tau[kk]) ** 2), cfg.prediction_sigma_max)
        reach = self.radius + cfg.person_radius
        # Beyond 5 sigma past contact the probability is below 1e-5: only nearer pairs are computed.
        near = np.flatnonzero(dist < reach + 5.0 * sigma)
        keep = np.ones(k)
        if near.size:
            q = 1.0 - disc_overlap_probability(dist[near], sigma[near], reach)
            # In pair order, so each node's product runs over its people in order, as over a row of all.
            np.multiply.at(keep, kk[near], q)
        return np.asarray(1.0 - keep)

    def _personal_space(self, kk: IntArray, pp: IntArray, rel: FloatArray, dist: FloatArray, f_max: FloatArray) -> None:
        """Raise ``f_max`` to the personal-space cost each pair puts on its node's footprint boundary: the
        field at the boundary point nearest the person and 45 degrees to either side (the anisotropic field
        can peak off that axis), in the person's frame; 1 when the person is inside the footprint. Pairs
        farther than 4 sigma (f < 3e-4) are left at 0."""
        c = self.social_cfg
        r_soc = self.radius + self.cfg.social_margin
        soc = np.flatnonzero(dist < r_soc + self._social_reach)
        if soc.size == 0:
            return
        if soc.size < dist.size:
            kk, pp, rel, dist = kk[soc], pp[soc], rel[soc], dist[soc]
        rx, ry = rel[:, 0:1], rel[:, 1:2]
        d_near = np.maximum(dist[:, None], 1e-12)
        ux = rx / d_near
        uy = ry / d_near
        qx = r_soc * (ux * _FAN_COS - uy * _FAN_SIN) - rx  # person to boundary
        qy = r_soc * (ux * _FAN_SIN + uy * _FAN_COS) - ry
        ch, sh = self._cos_h[pp][:, None], self._sin_h[pp][:, None]
        u = ch * qx + sh * qy
        w = -sh * qx + ch * qy
        if self._isotropic.any():
            su = np.where(u >= 0.0, c.sigma_front, c.sigma_rear)
            sw = np.full_like(su, c.sigma_side)
            iso = self._isotropic[pp][:, None]
            su = np.where(iso, c.sigma_front, su)
            sw = np.where(iso, c.sigma_front, sw)
            exponent = u * u / (2.0 * su * su) + w * w / (2.0 * sw * sw)
        else:
            # (2 s) s for each element's s, as the general branch computes it.
            front, rear = (2.0 * c.sigma_front) * c.sigma_front, (2.0 * c.sigma_rear) * c.sigma_rear
            exponent = u * u / np.where(u >= 0.0, front, rear) + w * w / ((2.0 * c.sigma_side) * c.sigma_side)
        f_pair = np.exp(-exponent).max(axis=1)
        f_pair = np.where(dist <= r_soc, 1.0, f_pair)  # person inside the footprint: 1
        np.maximum.at(f_max, kk, f_pair)

    def _people_pairs(self, xy: FloatArray, tau: FloatArray) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
        """The node-person pairs ``(kk, pp)`` that can carry any risk (within :meth:`_reach` of the person's
        predicted position at the node's time), sorted by node then person, with the offsets ``rel (n, 2)``
        from the node to the predicted position and their lengths ``dist (n,)``.

        With many people, only those whose predicted path over the nodes' horizons (a straight segment)
        meets the nodes' bounding box grown by the reach are paired; the nodes go in chunks of at most
        ``_CHUNK_PAIRS`` pairs. Every pair kept has its values computed by the same operations as if all
        pairs were.
        """
        k = xy.shape[0]
        people, positions, velocities = None, self._positions, self._velocities
        grow = self._reach_max
        if self._n_people > _FEW_PEOPLE:
            lo, hi = xy.min(axis=0) - grow, xy.max(axis=0) + grow
            a = positions + tau.min() * velocities
            b = positions + tau.max() * velocities
            people = np.flatnonzero(((np.maximum(a, b) >= lo) & (np.minimum(a, b) <= hi)).all(axis=1))
            positions, velocities = positions[people], velocities[people]
        step = max(1, _CHUNK_PAIRS // max(1, positions.shape[0]))
        parts = []
        for s in range(0, k, step):
            rel = positions[None, :, :] + tau[s : s + step, None, None] * velocities[None, :, :]  # (K, P, 2)
            rel -= xy[s : s + step, None, :]
            dist = np.hypot(rel[..., 0], rel[..., 1])
            kk, pp = np.nonzero(dist < grow)
            parts.append((kk + s, pp if people is None else people[pp], rel[kk, pp], dist[kk, pp]))
        if len(parts) == 1:
            return parts[0]
        kk_all, pp_all, rel_all, dist_all = (np.concatenate(arrays) for arrays in zip(*parts, strict=True))
        return kk_all, pp_all, rel_all, dist_all

    def _reach(self, sigma: float) -> float:
        """The farthest a person's predicted position can be from a node and still carry a risk, for a
        prediction uncertainty ``sigma`` (m): the collision reach at 5 sigma, or the social reach (with a
        slight excess, which only adds pairs whose risk is then computed as exactly 0)."""
        collision = self.radius + self.cfg.person_radius + 5.0 * sigma
        social = self.radius + self.cfg.social_margin + self._social_reach
        return max(collision, social) * (1.0 + 1e-9) + 1e-9

    def node_risk(self, xy: FloatArray, t: FloatArray) -> FloatArray:
        """``(K,)`` risk of nodes at positions ``(K, 2)`` and absolute times ``(K,)``: ``1 - prod(1 - p)``,
        static and social risks not counted where no worse than the root's (see the module docstring)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        p_static = no_worse_than_root(self.static_risk(xy), self._static_root)
        p_people, p_social = self.people_risk(xy, np.asarray(t, dtype=float).reshape(-1))
        p_social = no_worse_than_root(p_social, self._social_root)
        return np.asarray(1.0 - (1.0 - p_static) * (1.0 - p_people) * (1.0 - p_social))

    @property
    def n_obstacle_points(self) -> int:
        return int(self._n_points)


__all__ = ["RiskModel", "disc_overlap_probability", "no_worse_than_root", "sample_segments"]
