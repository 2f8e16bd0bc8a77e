"""Navigation in the loop: the pool's motion-capture stream as the controller sees it.

One sensor model for the simulator and the hardware twin (`coralplan.hardware.twin`
imports it from here). The controller acts on `MocapNavigation.estimate`, never on
the true state:

- the vehicle's rigid body is sampled every `1 / rate_hz` with Gaussian position
  noise (`pos_sd_m`) and a Gaussian rotation-vector noise (`rot_sd_deg`);
- a sample reaches the controller `latency_s` after it was taken;
- pose-dependent occlusion (`MarkerOcclusion`): the vehicle's marker tree
  (`marker_tree_m`, body frame) is tracked only while at least `min_markers` of
  its markers are each seen by at least `min_cameras_per_marker` of the pool's
  cameras (`cameras_m`, world); a camera sees a marker when it lies within
  `marker_cone_deg` of the tree's up axis (the hull hides the rest: the tree
  faces away) and the line of sight misses every colony's bounding sphere;
- plus a small random component for what geometry does not model (bubbles,
  reflections, marker swaps): bursts start as a Poisson process
  (`dropout_per_s`) and last a uniform `dropout_s` range; an occluded sample is
  lost and the estimate holds the last received one;
- velocity is an exponential moving average (weight `velocity_filter`) of the
  differences between consecutive received samples;
- body rates come from the gyro: true rate plus Gaussian noise (`gyro_sd_rad_s`).

`noisy_poses` and `dropouts` are the same noise and occlusion laws in batch form
(the twin's exported mocap take uses them for the target's rigid body).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np


def rotvec_to_mat(rv: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of rotation vectors (N, 3) (Rodrigues; cheap for
    the one-sample calls of the stream, where scipy's Rotation dominates)."""
    theta = np.linalg.norm(rv, axis=1)
    k = rv / np.where(theta > 1e-12, theta, 1.0)[:, None]
    kx = np.zeros((len(rv), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx -= kx.transpose(0, 2, 1)
    s, c = np.sin(theta)[:, None, None], (1 - np.cos(theta))[:, None, None]
    return np.eye(3) + s * kx + c * (kx @ kx)


def noisy_poses(
    pos: np.ndarray, rot: np.ndarray, pos_sd_m: float, rot_sd_deg: float, rng
) -> tuple[np.ndarray, np.ndarray]:
    """Mocap measurements of poses (N, 3) / (N, 3, 3): additive position noise and a
    small random rotation applied in the body frame."""
    pos = pos + pos_sd_m * rng.standard_normal(pos.shape)
    rv = np.radians(rot_sd_deg) * rng.standard_normal((len(rot), 3))
    return pos, rot @ rotvec_to_mat(rv)


def dropouts(n: int, rate_hz: float, per_s: float, burst_s: tuple[float, float], rng) -> np.ndarray:
    """Boolean (n,) occlusion flags of n samples at `rate_hz`: Poisson bursts of
    uniform length."""
    occ = np.zeros(n, bool)
    duration = n / rate_hz
    for _ in range(rng.poisson(per_s * duration)):
        start = rng.uniform(0, duration)
        length = rng.uniform(*burst_s)
        occ[int(start * rate_hz) : int((start + length) * rate_hz) + 1] = True
    return occ


class MarkerOcclusion:
    """Line-of-sight test of the vehicle's marker tree against the pool's cameras.

    `params` holds cameras_m, marker_tree_m, marker_cone_deg, min_cameras_per_marker
    and min_markers (`config.sim.navigation`); `colonies` is a sequence of (centre
    (3,), radius) bounding spheres (`scene.colony_spheres`) that block a sight line
    passing through them.
    """

    def __init__(self, params: Mapping[str, Any], colonies=()):
        self.cameras = np.asarray(params["cameras_m"], float).reshape(-1, 3)
        self.markers = np.asarray(params["marker_tree_m"], float).reshape(-1, 3)
        self.cos_cone = float(np.cos(np.radians(params["marker_cone_deg"])))
        self.min_cameras = int(params["min_cameras_per_marker"])
        self.min_markers = int(params["min_markers"])
        self.centres = np.array([c for c, _ in colonies], float).reshape(-1, 3)
        self.radii = np.array([r for _, r in colonies], float)
        # A sight line whose both ends lie above every sphere's top misses them all
        # (height is linear along it): the exact shortcut of the usual case.
        self.top = float((self.centres[:, 2] + self.radii).max()) if len(self.radii) else -np.inf
        self.camera_floor = float(self.cameras[:, 2].min())
        self.cam2 = (self.cameras * self.cameras).sum(axis=1)
        # Shortcut of the usual case, exact: with every marker below every camera and
        # above every sphere, a sight line rises (within 90 deg of the vertical) and
        # misses the colonies, so a tree tilted less than cone - 90 deg sees them all.
        self.marker_list = self.markers.tolist()
        margin = np.radians(float(params["marker_cone_deg"]) - 90.0)
        self.cos_margin = float(np.cos(margin)) if margin > 0 else 2.0  # 2: never
        enough = len(self.markers) >= self.min_markers and len(self.cameras) >= self.min_cameras
        self.shortcut = enough and self.camera_floor > self.top

    def seen(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """(markers, cameras) bool: which camera sees which marker at this pose."""
        mk = pos + self.markers @ rot.T  # (M, 3) world
        # On (M, K) arrays, without the (M, K, 3) rays (this runs at the mocap rate):
        # |c - m|^2 and (c - m) . up for every marker m and camera c.
        cams, up = self.cameras, rot[:, 2]
        dist2 = self.cam2[None] + (mk * mk).sum(axis=1)[:, None] - 2.0 * mk @ cams.T
        facing = (cams @ up)[None] - (mk @ up)[:, None] > self.cos_cone * np.sqrt(dist2)
        if min(self.camera_floor, float(mk[:, 2].min())) <= self.top:
            ray = cams[None] - mk[:, None]  # (M, K, 3) marker -> camera
            # Closest point of each sight line to each colony centre (M, K, C).
            rel = self.centres[None, None] - mk[:, None, None]  # (M, 1, C, 3)
            s = np.clip(np.einsum("mkj,mkcj->mkc", ray, rel) / dist2[..., None], 0.0, 1.0)
            gap = rel - s[..., None] * ray[:, :, None]
            blocked = (np.einsum("mkcj,mkcj->mkc", gap, gap) < self.radii**2).any(axis=2)
            facing &= ~blocked
        return facing

    def tracked(self, pos: np.ndarray, rot: np.ndarray) -> bool:
        """Whether the rigid body is solved at this pose (enough markers triangulated)."""
        r20, r21, r22 = rot[2].tolist()
        if self.shortcut and r22 > self.cos_margin:
            z = float(pos[2])
            heights = [z + r20 * x + r21 * y + r22 * w for x, y, w in self.marker_list]
            if max(heights) < self.camera_floor and min(heights) > self.top:
                return True
        per_marker = np.count_nonzero(self.seen(pos, rot), axis=1)
        return int(np.count_nonzero(per_marker >= self.min_cameras)) >= self.min_markers


@dataclass
class Estimate:
    """What the controller knows at one instant (world frame; body rates)."""

    pos: np.ndarray
    rot: np.ndarray  # body -> world
    vel: np.ndarray
    omega: np.ndarray


class MocapNavigation:
    """Streaming motion capture with latency, noise, dropouts and hold-last.

    `params` holds rate_hz, latency_s, pos_sd_m, rot_sd_deg, dropout_per_s,
    dropout_s, velocity_filter, gyro_sd_rad_s and the occlusion keys of
    `MarkerOcclusion` (`config.sim.navigation`); `colonies` the bounding spheres
    that block sight lines.
    """

    BLOCK = 256  # samples whose noise is drawn at once

    def __init__(self, params: Mapping[str, Any], rng: np.random.Generator, colonies=()):
        self.p = dict(params)
        self.rng = rng
        self.occlusion = MarkerOcclusion(self.p, colonies)
        self.hidden = 0  # samples lost to the pose (the marker tree not tracked)
        self.period = 1.0 / float(self.p["rate_hz"])
        self._next_sample = 0.0
        self._block_i = self._gyro_i = self.BLOCK
        self._occluded_until = -1.0
        self._pending: deque = deque()  # (t_available, t_sample, pos, rot)
        # Per-sample constants, hoisted (the same products as written inline).
        self._start_p = float(self.p["dropout_per_s"]) * self.period
        self._latency = self.p["latency_s"]
        self._last: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        # What the stream delivered: (t_sample, pos, rot, received) per sample.
        self.samples: list[tuple[float, np.ndarray, np.ndarray, bool]] = []

    def due(self, t: float) -> bool:
        return t + 1e-9 >= self._next_sample

    def _draw(self) -> None:
        """Noise for the next block of samples at once (per-sample numpy calls would
        dominate the physics step's cost)."""
        n, p = self.BLOCK, self.p
        self._block_pos = p["pos_sd_m"] * self.rng.standard_normal((n, 3))
        rv = np.radians(p["rot_sd_deg"]) * self.rng.standard_normal((n, 3))
        self._block_rot = rotvec_to_mat(rv)
        self._block_u = self.rng.random((n, 2)).tolist()
        self._block_i = 0

    def sample(self, t: float, pos_true: np.ndarray, rot_true: np.ndarray) -> None:
        """Capture the rigid body at time `t` (call when `due(t)`)."""
        self._next_sample += self.period
        if self._block_i >= self.BLOCK:
            self._draw()
        j = self._block_i
        self._block_i += 1
        u_start, u_len = self._block_u[j]
        if t >= self._occluded_until and u_start < self._start_p:
            lo, hi = self.p["dropout_s"]
            self._occluded_until = t + lo + (hi - lo) * u_len
        pos = pos_true + self._block_pos[j]
        rot = rot_true @ self._block_rot[j]
        received = t >= self._occluded_until
        if not self.occlusion.tracked(pos_true, rot_true):
            received = False
            self.hidden += 1
        self.samples.append((t, pos, rot, received))
        if received:
            self._pending.append((t + self._latency, t, pos, rot))

    def _receive(self, t: float) -> None:
        while self._pending and self._pending[0][0] <= t + 1e-9:
            _, ts, pos, rot = self._pending.popleft()
            if self._last is None:
                self._last = (ts, pos, rot, np.zeros(3))
                continue
            t0, p0, _, v0 = self._last
            # v0 + f ((pos - p0) / (ts - t0) - v0), elementwise on Python floats.
            f, dt = self.p["velocity_filter"], ts - t0
            (x, y, z), (x0, y0, z0), (a, b, c) = pos.tolist(), p0.tolist(), v0.tolist()
            v = np.array([
                a + f * ((x - x0) / dt - a),
                b + f * ((y - y0) / dt - b),
                c + f * ((z - z0) / dt - c),
            ])  # fmt: skip
            self._last = (ts, pos, rot, v)

    def estimate(self, t: float, omega_true: np.ndarray) -> Estimate | None:
        """The latest received sample at time `t` (None before the first arrives)."""
        self._receive(t)
        if self._last is None:
            return None
        _, pos, rot, vel = self._last
        if self._gyro_i >= self.BLOCK:
            self._gyro = self.p["gyro_sd_rad_s"] * self.rng.standard_normal((self.BLOCK, 3))
            self._gyro_i = 0
        self._gyro_i += 1
        return Estimate(pos, rot, vel, omega_true + self._gyro[self._gyro_i - 1])

    def prime(self, pos_true: np.ndarray, rot_true: np.ndarray) -> None:
        """Start from a received sample at t = 0 (the vehicle sits still at its start
        pose long enough before execution for the stream to have settled)."""
        pos, rot = noisy_poses(
            pos_true[None], rot_true[None], self.p["pos_sd_m"], self.p["rot_sd_deg"], self.rng
        )
        self._last = (-self.period, pos[0], rot[0], np.zeros(3))
