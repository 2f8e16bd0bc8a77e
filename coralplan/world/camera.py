"""Camera projection of registered geometry: the reference mask of every logged frame,
shared by the simulator and the hardware logs.

The reference mask is the registered target geometry (the colony's triangles in
its body frame, posed by the target-reference pose) projected with the camera
intrinsics and extrinsics (the arithmetic of `cv2.projectPoints`), one `cv2.fillConvexPoly`
per triangle (a single `fillPoly` over all triangles fills even-odd and leaves
holes), clipped to the image by construction. Triangles crossing the near plane
are clipped against it first. Projection ignores occlusion, as a reference from
registered geometry does. Filling is supersampled (`sim.camera.ref_supersample`)
and reduced by majority, because `fillConvexPoly` marks every pixel an edge
touches while the renderer samples pixel centres. (The observed mask, MuJoCo's
segmentation render, is the simulator's: `coralplan.sim.episode`.)

Intrinsics of a MuJoCo camera: fy = (H/2)/tan(fovy/2), fx = fy, principal point
at the image centre. In OpenCV's convention pixel centres sit at integer
coordinates, so the centre is ((W-1)/2, (H-1)/2). MuJoCo camera frame -> OpenCV
camera frame: R_wc(opencv) = cam_xmat @ diag(1, -1, -1).
"""

from __future__ import annotations

import cv2
import numpy as np

NEAR_M = 0.01
_SHIFT = 4  # fixed-point bits for sub-pixel polygon vertices
_LIMIT = 1e5  # clamp far-off projections so fixed-point coordinates cannot overflow


def intrinsics_cv(fovy_deg: float, width: int, height: int) -> np.ndarray:
    fy = (height / 2) / np.tan(np.radians(fovy_deg) / 2)
    return np.array([[fy, 0, (width - 1) / 2], [0, fy, (height - 1) / 2], [0, 0, 1.0]])


def world_to_camera(points: np.ndarray, cam_pos: np.ndarray, cam_xmat: np.ndarray) -> np.ndarray:
    """World points (..., 3) -> OpenCV camera frame (x right, y down, z forward)."""
    r_wc = np.asarray(cam_xmat, float).reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
    return (np.asarray(points, float) - cam_pos) @ r_wc


def _clip_near(tri: np.ndarray) -> np.ndarray | None:
    """Sutherland-Hodgman clip of one camera-frame triangle against z = NEAR_M."""
    out = []
    for i in range(3):
        a, b = tri[i], tri[(i + 1) % 3]
        ina, inb = a[2] > NEAR_M, b[2] > NEAR_M
        if ina:
            out.append(a)
        if ina != inb:
            t = (NEAR_M - a[2]) / (b[2] - a[2])
            out.append(a + t * (b - a))
    return np.array(out) if len(out) >= 3 else None


def project_mask(
    triangles_world: np.ndarray,
    cam_pos: np.ndarray,
    cam_xmat: np.ndarray,
    k: np.ndarray,
    shape: tuple[int, int],
    supersample: int = 1,
) -> np.ndarray:
    """Projected reference mask (H, W) bool of world-frame triangles (T, 3, 3), posed by a
    MuJoCo camera (position and xmat)."""
    cam = world_to_camera(triangles_world, cam_pos, cam_xmat)
    return project_camera_triangles(cam, k, shape, supersample)


def project_camera_triangles(
    triangles_cam: np.ndarray,
    k: np.ndarray,
    shape: tuple[int, int],
    supersample: int = 1,
    dist: np.ndarray | None = None,
    r_max: float | None = None,
) -> np.ndarray:
    """Reference mask (H, W) bool of OpenCV camera-frame triangles (T, 3, 3).

    The one projection of registered geometry, for the simulator and the
    hardware logs. `dist` (OpenCV distortion coefficients) comes with `r_max`,
    the normalised radius up to which the distortion stays monotonic: points are
    clamped to it before distortion so that far-off geometry cannot fold back
    into the image. `fillConvexPoly` marks every pixel an edge touches, where
    the renderer samples pixel centres; thin structures (branches) come out fat.
    With `supersample` f > 1 the triangles are filled at f times the resolution
    and a pixel is set when at least half of its f x f sub-pixels are, which
    approximates pixel-centre coverage.
    """
    f = max(1, int(supersample))
    if f == 1:
        return _fill(triangles_cam, k, shape, dist, r_max).astype(bool)
    kk = np.array(k, float)
    kk[0, 0] *= f
    kk[1, 1] *= f
    kk[:2, 2] = (kk[:2, 2] + 0.5) * f - 0.5  # pixel centres stay at integer coordinates
    big = _fill(triangles_cam, kk, (shape[0] * f, shape[1] * f), dist, r_max)
    return _majority(big, f)


def _majority(big: np.ndarray, f: int) -> np.ndarray:
    """(H, W) bool: whether at least half of each f x f block of the 0/1 uint8 mask `big`
    (H*f, W*f) is set. The same as summing each block, in two cheap passes: the f
    sub-rows add up in uint8 (at most f, and f is far below 256), then the f sub-columns; for f = 4 those are
    the 4 bytes of one uint32, summed by one multiplication into its top byte (no carry,
    whatever the byte order, as each sum is at most 16). A block sum over two strided
    axes costs about 10 times more and is a sixth of an episode's time."""
    h, w = big.shape[0] // f, big.shape[1] // f
    rows = big.reshape(h, f, w * f)
    sub = rows[:, 0].copy()
    for i in range(1, f):
        sub += rows[:, i]
    if f == 4:
        votes = (sub.view(np.uint32) * np.uint32(0x01010101)) >> np.uint32(24)
    else:
        votes = sub.reshape(h, w, f).sum(axis=2, dtype=np.uint16)
    return votes * 2 >= f * f


def _project_points(points: np.ndarray, k: np.ndarray, dist: np.ndarray | None) -> np.ndarray:
    """(N, 2) pixel coordinates of camera-frame points (N, 3) with z > 0: the arithmetic
    of `cv2.projectPoints` with zero rotation and translation, bit for bit (the same
    operations in the same order, tested), without its per-call cost (a sixth of a
    reference mask). Its radial and tangential model of up to 12 coefficients; a tilted
    sensor (14) goes to OpenCV."""
    if dist is not None and np.asarray(dist).size > 12:
        uv, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), k, dist)
        return uv.reshape(-1, 2)
    iz = 1.0 / points[:, 2]
    x, y = points[:, 0] * iz, points[:, 1] * iz
    if dist is not None:
        c = np.zeros(12)
        c[: np.asarray(dist).size] = np.asarray(dist, float).ravel()
        r2 = x * x + y * y
        r4 = r2 * r2
        r6 = r4 * r2
        a1, a2, a3 = 2 * x * y, r2 + 2 * x * x, r2 + 2 * y * y
        cdist = 1 + c[0] * r2 + c[1] * r4 + c[4] * r6
        icdist2 = 1.0 / (1 + c[5] * r2 + c[6] * r4 + c[7] * r6)
        x, y = (
            x * cdist * icdist2 + c[2] * a1 + c[3] * a2 + c[8] * r2 + c[9] * r4,
            y * cdist * icdist2 + c[2] * a3 + c[3] * a1 + c[10] * r2 + c[11] * r4,
        )
    return np.stack([x * k[0, 0] + k[0, 2], y * k[1, 1] + k[1, 2]], axis=1)


def _fill(cam, k, shape, dist=None, r_max=None) -> np.ndarray:
    """uint8 (H, W) mask: one fillConvexPoly per (near-clipped) triangle."""
    h, w = shape
    mask = np.zeros((h, w), np.uint8)
    cam = np.asarray(cam, float)
    z = cam[..., 2]
    front = np.all(z > NEAR_M, axis=1)
    cross = ~front & np.any(z > NEAR_M, axis=1)
    lim = np.array([w, h]) * (1 << _SHIFT)

    def fixed_point(points: np.ndarray) -> np.ndarray:
        points = points.reshape(-1, 3)
        if r_max is not None:  # onto the plane z = 1, clamped to the monotonic radius
            xy = points[:, :2] / points[:, 2:3]
            rad = np.hypot(xy[:, 0], xy[:, 1])
            xy = xy * np.where(rad > r_max, r_max / np.maximum(rad, 1e-12), 1.0)[:, None]
            points = np.concatenate([xy, np.ones((len(xy), 1))], axis=1)
        uv = np.clip(_project_points(points, k, dist), -_LIMIT, _LIMIT)
        return np.round(uv * (1 << _SHIFT)).astype(np.int32)

    if front.any():
        tri = fixed_point(cam[front]).reshape(-1, 3, 2)
        # Skip triangles wholly outside the image (most of them at close range).
        lo, hi = tri.min(axis=1), tri.max(axis=1)
        keep = np.all(hi >= 0, axis=1) & np.all(lo < lim, axis=1)
        # About a thousand calls a frame: positional arguments and a list of views
        # halve the Python overhead around each fill.
        fill, line = cv2.fillConvexPoly, cv2.LINE_8
        for p in list(tri[keep]):
            fill(mask, p, 1, line, _SHIFT)
    for t in cam[cross]:
        poly = _clip_near(t)
        if poly is not None:
            cv2.fillConvexPoly(mask, fixed_point(poly), 1, lineType=cv2.LINE_8, shift=_SHIFT)
    return mask
