"""Reader and writer of the hardware log format (resources/hardware/README.md).

One folder per physical episode. The reader checks everything it can and raises
`HardwareLogError` naming the folder, the file and the row or key; it never
repairs a log silently: what it drops (occluded or duplicate mocap samples) is
counted and reported by the merge.
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from coralplan.io import atomic_dir, atomic_path, write_json, write_text

FORMAT_VERSION = 1
FOLDER_RE = re.compile(r"^[A-Za-z0-9_.-]+$")
MANIFEST_COLUMNS = (
    "episode_id",
    "pair_id",
    "target",
    "repetition",
    "requested_primitive",
    "task_text",
    "layout_id",
)
FRAME_COLUMNS = ("frame", "t_vehicle_s", "status")
FRAME_STATUS = ("ok", "corrupt")
REQUIRED_EPISODE_KEYS = (
    "format_version",
    "platform",
    "vehicle_rigid_body",
    "target_rigid_body",
    "execution_start_vehicle_s",
    "executed_primitive",
)
PLATFORMS = ("hardware", "hardware_emulated")
MOTIVE_HEADER_LINES = 7  # metadata, blank, type, name, id, kind, axis

# Motive global frame (Y up) -> world frame (Z up): x = x, y = -z, z = y.
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


class HardwareLogError(ValueError):
    """A log folder is malformed; the message names the folder, file and row or key."""


@dataclass
class RigidBodyTrack:
    """Tracked samples of one rigid body (occluded samples already dropped)."""

    name: str
    t: np.ndarray  # mocap-clock seconds, strictly increasing
    pos: np.ndarray  # (n, 3), mocap axes
    quat_xyzw: np.ndarray  # (n, 4), Motive order
    n_occluded: int = 0
    n_duplicate: int = 0


@dataclass
class Calibration:
    width: int
    height: int
    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    t_vehicle_camera: np.ndarray  # (3,)
    q_vehicle_camera: np.ndarray  # (4,) wxyz

    def as_json(self) -> dict[str, Any]:
        return {
            "image_width": int(self.width),
            "image_height": int(self.height),
            "camera_matrix": np.asarray(self.camera_matrix, float).tolist(),
            "dist_coeffs": np.asarray(self.dist_coeffs, float).ravel().tolist(),
            "vehicle_from_camera": {
                "translation": np.asarray(self.t_vehicle_camera, float).tolist(),
                "quaternion_wxyz": np.asarray(self.q_vehicle_camera, float).tolist(),
            },
        }


@dataclass
class TargetGeometry:
    target: str
    reference_point: np.ndarray  # (3,) target frame
    vertices: np.ndarray  # (n, 3) target frame
    triangles: np.ndarray  # (m, 3) int

    def as_json(self) -> dict[str, Any]:
        return {
            "target": self.target,
            "units": "m",
            "reference_point": np.asarray(self.reference_point, float).tolist(),
            "vertices": np.round(np.asarray(self.vertices, float), 6).tolist(),
            "triangles": np.asarray(self.triangles, int).tolist(),
        }


@dataclass
class HardwareLog:
    folder: Path
    manifest: dict[str, Any]
    episode: dict[str, Any]
    raw_text: str
    mocap_rate_hz: float
    vehicle: RigidBodyTrack
    target: RigidBodyTrack
    sync_events: pd.DataFrame | None
    frames: pd.DataFrame  # frame, t_vehicle_s, status (file order)
    calibration: Calibration
    geometry: TargetGeometry
    masks: dict[int, np.ndarray] = field(default_factory=dict)  # frame -> bool mask

    @property
    def episode_id(self) -> str:
        return self.manifest["episode_id"]

    @property
    def labelled(self) -> bool:
        return is_labelled(self.manifest)


def is_labelled(manifest: dict[str, Any]) -> bool:
    return bool(manifest.get("requested_primitive")) and bool(manifest.get("task_text"))


def list_log_folders(logs_dir: str | Path) -> list[Path]:
    """Episode folders under `logs_dir`, sorted by name."""
    root = Path(logs_dir)
    if not root.is_dir():
        raise HardwareLogError(f"hardware logs folder {root} does not exist")
    folders = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    for p in folders:
        if not FOLDER_RE.match(p.name):
            raise HardwareLogError(f"{p}: folder name must match {FOLDER_RE.pattern}")
    return folders


def _err(folder: Path, name: str, msg: str) -> HardwareLogError:
    return HardwareLogError(f"{folder}/{name}: {msg}")


def _require(folder: Path, name: str) -> Path:
    path = folder / name
    if not path.is_file():
        raise _err(folder, name, "file is missing")
    return path


def read_manifest_row(folder: str | Path) -> dict[str, Any]:
    folder = Path(folder)
    path = _require(folder, "manifest.csv")
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
        fieldnames = rows[0].keys() if rows else []
    if len(rows) != 1:
        raise _err(folder, "manifest.csv", f"expected exactly one data row, found {len(rows)}")
    missing = [c for c in MANIFEST_COLUMNS if c not in fieldnames]
    if missing:
        raise _err(folder, "manifest.csv", f"missing columns {missing}")
    row = {c: (rows[0][c] or "").strip() for c in MANIFEST_COLUMNS}
    if row["episode_id"] != folder.name:
        raise _err(
            folder,
            "manifest.csv",
            f"row 2: episode_id '{row['episode_id']}' is not the folder name",
        )
    if row["repetition"]:
        try:
            row["repetition"] = int(row["repetition"])
        except ValueError:
            raise _err(folder, "manifest.csv", f"row 2: repetition '{row['repetition']}'") from None
    else:
        row["repetition"] = None
    for key in ("pair_id", "target", "requested_primitive", "task_text", "layout_id"):
        row[key] = row[key] or None
    return row


def read_episode_json(folder: Path) -> dict[str, Any]:
    path = _require(folder, "episode.json")
    try:
        ep = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise _err(folder, "episode.json", f"not valid JSON: {exc}") from None
    missing = [k for k in REQUIRED_EPISODE_KEYS if k not in ep]
    if missing:
        raise _err(folder, "episode.json", f"missing keys {missing}")
    if ep["format_version"] != FORMAT_VERSION:
        raise _err(folder, "episode.json", f"format_version {ep['format_version']} is not 1")
    if ep["platform"] not in PLATFORMS:
        raise _err(folder, "episode.json", f"platform '{ep['platform']}' not in {PLATFORMS}")
    if ep.get("mocap_up_axis", "y") not in ("y", "z"):
        raise _err(folder, "episode.json", "mocap_up_axis must be 'y' or 'z'")
    for key in ("execution_start_vehicle_s", "primitive_start_vehicle_s"):
        required = key == "execution_start_vehicle_s"
        if (required or ep.get(key) is not None) and not isinstance(ep.get(key), int | float):
            raise _err(folder, "episode.json", f"key '{key}' must be a number")
    off = ep.get("clock_offset_s")
    if off is not None and not isinstance(off, int | float):
        raise _err(folder, "episode.json", "key 'clock_offset_s' must be a number or null")
    axis = ep.get("survey_axis")
    if axis is not None and (len(axis) != 3 or not np.isfinite(axis).all()):
        raise _err(folder, "episode.json", "key 'survey_axis' must be 3 numbers or null")
    return ep


def _float_cell(text: str) -> float:
    text = text.strip()
    return float(text) if text else math.nan


def read_motive_csv(path: Path, bodies: tuple[str, ...]) -> tuple[float, dict[str, RigidBodyTrack]]:
    """Parse a Motive rigid-body CSV export; return (capture rate, tracks of `bodies`)."""
    folder, name = path.parent, path.name
    with open(path, encoding="utf-8-sig", newline="") as fh:
        lines = list(csv.reader(fh))
    if len(lines) < MOTIVE_HEADER_LINES:
        raise _err(folder, name, f"expected {MOTIVE_HEADER_LINES} header lines (Motive layout)")
    meta_cells = lines[0]
    meta = {
        meta_cells[i].strip(): meta_cells[i + 1].strip() for i in range(0, len(meta_cells) - 1, 2)
    }
    if meta.get("Rotation Type") != "Quaternion":
        raise _err(folder, name, "row 1: 'Rotation Type' must be Quaternion")
    if meta.get("Length Units") != "Meters":
        raise _err(folder, name, "row 1: 'Length Units' must be Meters")
    try:
        rate = float(meta["Capture Frame Rate"])
    except (KeyError, ValueError):
        raise _err(folder, name, "row 1: 'Capture Frame Rate' missing or not a number") from None
    types, names, _ids, kinds, axes = lines[2], lines[3], lines[4], lines[5], lines[6]
    if len(axes) < 2 or axes[0].strip() != "Frame" or not axes[1].strip().startswith("Time"):
        raise _err(folder, name, "row 7: expected 'Frame,Time (Seconds),...'")
    columns: dict[str, dict[str, int]] = {}
    for j in range(2, len(axes)):
        if j >= len(types) or types[j].strip() != "Rigid Body":
            continue
        key = {"Rotation": "q", "Position": "p"}.get(kinds[j].strip())
        if key is None:
            continue
        columns.setdefault(names[j].strip(), {})[key + axes[j].strip().lower()] = j
    data = lines[MOTIVE_HEADER_LINES:]
    want = ("qx", "qy", "qz", "qw", "px", "py", "pz")
    for body in bodies:
        cols = columns.get(body)
        if cols is None or any(k not in cols for k in want):
            raise _err(folder, name, f"no quaternion+position columns for rigid body '{body}'")
    picks = [[columns[body][k] for k in want] for body in bodies]
    try:
        ts, vals, rows = _motive_samples(data, picks)
    except (IndexError, ValueError):
        ts = None  # a bad cell: the checking reader below names it
    tracks = {}
    for b, body in enumerate(bodies):
        if ts is None:
            body_ts, body_vals, body_rows = _motive_samples_checked(
                folder, name, data, picks[b], body
            )
        else:
            body_ts, body_vals, body_rows = ts, vals[b], rows
        try:
            tracks[body] = rigid_body_track(body, body_ts, body_vals, body_rows)
        except ValueError as exc:
            raise _err(folder, name, str(exc)) from None
    return rate, tracks


def _motive_samples(
    data: list[list[str]], picks: list[list[int]]
) -> tuple[list[float], list[list[list[float]]], list[str]]:
    """Times, the picked cells of each body (NaN where blank) and the row names of the
    data rows, in one pass; raises IndexError/ValueError at any bad cell, for
    `_motive_samples_checked` to name. float() strips whitespace as _float_cell does."""
    nan = math.nan
    ts, rows = [], []
    vals: list[list[list[float]]] = [[] for _ in picks]
    for i, row in enumerate(data, start=MOTIVE_HEADER_LINES + 1):
        if not row or not any(map(str.strip, row)):
            continue
        ts.append(float(row[1]))
        n = len(row)
        for out, pick in zip(vals, picks, strict=True):
            out.append([(float(row[j]) if row[j].strip() else nan) if j < n else nan for j in pick])
        rows.append(f"row {i}")
    return ts, vals, rows


def _motive_samples_checked(
    folder: Path, name: str, data: list[list[str]], pick: list[int], body: str
) -> tuple[list[float], list[list[float]], list[str]]:
    """One body's samples, cell by cell, raising the error that names the bad row."""
    ts, vals, rows = [], [], []
    for i, row in enumerate(data, start=MOTIVE_HEADER_LINES + 1):
        if not row or not any(c.strip() for c in row):
            continue
        try:
            t = float(row[1])
        except (IndexError, ValueError):
            raise _err(folder, name, f"row {i}: time cell is not a number") from None
        cells = [row[j] if j < len(row) else "" for j in pick]
        try:
            vals.append([_float_cell(c) for c in cells])
        except ValueError:
            raise _err(folder, name, f"row {i}: non-numeric cell for '{body}'") from None
        ts.append(t)
        rows.append(f"row {i}")
    return ts, vals, rows


def rigid_body_track(
    body: str, t: list[float], qxyzw_pxyz: list[list[float]], where: list[str]
) -> RigidBodyTrack:
    """The sample rules of every mocap source, in recording order.

    A sample with any NaN is occluded and dropped; a later sample at the time
    of the last kept one is a duplicate and dropped; a decreasing time is an
    error (ValueError naming `where[i]`, the sample's row or message).
    """
    ts, vals, n_occ, n_dup = [], [], 0, 0
    last_t = -math.inf
    for ti, v, at in zip(t, qxyzw_pxyz, where, strict=True):
        if ti < last_t:
            raise ValueError(f"{at}: time {ti} decreases (previous {last_t})")
        if any(map(math.isnan, v)):
            n_occ += 1  # occlusion: blank cells (folder) or NaN pose (bag)
            continue
        if ti == last_t:
            n_dup += 1
            continue
        last_t = ti
        ts.append(ti)
        vals.append(v)
    arr = np.asarray(vals, dtype=float).reshape(-1, 7)
    return RigidBodyTrack(
        name=body,
        t=np.asarray(ts, dtype=float),
        pos=arr[:, 4:7],
        quat_xyzw=arr[:, 0:4],
        n_occluded=n_occ,
        n_duplicate=n_dup,
    )


def read_frames(folder: Path) -> pd.DataFrame:
    path = _require(folder, "camera_frames.csv")
    try:
        df = pd.read_csv(path, dtype={"status": str}, keep_default_na=False)
    except Exception as exc:  # noqa: BLE001 - any parse failure names the file
        raise _err(folder, "camera_frames.csv", f"cannot be read: {exc}") from None
    missing = [c for c in FRAME_COLUMNS if c not in df.columns]
    if missing:
        raise _err(folder, "camera_frames.csv", f"missing columns {missing}")
    for i, (fr, t, st) in enumerate(
        zip(df["frame"], df["t_vehicle_s"], df["status"], strict=True), start=2
    ):
        try:
            if int(fr) != float(fr) or int(fr) < 0:
                raise ValueError
            float(t)
        except (TypeError, ValueError):
            raise _err(folder, "camera_frames.csv", f"row {i}: bad frame or t_vehicle_s") from None
        if st not in FRAME_STATUS:
            raise _err(folder, "camera_frames.csv", f"row {i}: status '{st}' not in {FRAME_STATUS}")
    df = df[list(FRAME_COLUMNS)].astype({"frame": "int64", "t_vehicle_s": "float64"})
    dup = df["frame"].duplicated()
    if dup.any():
        i = int(np.flatnonzero(dup.to_numpy())[0]) + 2
        raise _err(
            folder, "camera_frames.csv", f"row {i}: duplicate frame {df['frame'].iloc[i - 2]}"
        )
    if len(df) == 0:
        raise _err(folder, "camera_frames.csv", "no frames")
    return df.reset_index(drop=True)


def read_calibration(folder: Path) -> Calibration:
    path = _require(folder, "calibration.json")
    try:
        c = json.loads(path.read_text(encoding="utf-8"))
        k = np.asarray(c["camera_matrix"], dtype=float)
        d = np.asarray(c["dist_coeffs"], dtype=float).ravel()
        ext = c["vehicle_from_camera"]
        t = np.asarray(ext["translation"], dtype=float)
        q = np.asarray(ext["quaternion_wxyz"], dtype=float)
        w, h = int(c["image_width"]), int(c["image_height"])
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
        raise _err(folder, "calibration.json", f"missing or malformed key: {exc!r}") from None
    try:
        return checked_calibration(w, h, k, d, t, q)
    except ValueError as exc:
        raise _err(folder, "calibration.json", str(exc)) from None


def checked_calibration(w: int, h: int, k, d, t, q_wxyz) -> Calibration:
    """A Calibration from raw values (any source), checked; the quaternion normalised."""
    k, d = np.asarray(k, float), np.asarray(d, float).ravel()
    t, q = np.asarray(t, float), np.asarray(q_wxyz, float)
    if k.shape != (3, 3) or d.size not in (4, 5, 8, 12, 14) or t.shape != (3,) or q.shape != (4,):
        raise ValueError("shape of camera_matrix/dist_coeffs/extrinsics")
    if w <= 0 or h <= 0 or abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise ValueError("image size or quaternion norm")
    return Calibration(w, h, k, d, t, q / np.linalg.norm(q))


def read_geometry(folder: Path) -> TargetGeometry:
    path = _require(folder, "target_geometry.json")
    try:
        g = json.loads(path.read_text(encoding="utf-8"))
        verts = np.asarray(g["vertices"], dtype=float)
        tris = np.asarray(g["triangles"], dtype=np.int64)
        ref = np.asarray(g.get("reference_point", [0.0, 0.0, 0.0]), dtype=float)
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as exc:
        raise _err(folder, "target_geometry.json", f"missing or malformed key: {exc!r}") from None
    if g.get("units", "m") != "m":
        raise _err(folder, "target_geometry.json", "units must be 'm'")
    if verts.ndim != 2 or verts.shape[1] != 3 or tris.ndim != 2 or tris.shape[1] != 3:
        raise _err(folder, "target_geometry.json", "vertices (n,3) and triangles (m,3) expected")
    if len(tris) == 0 or tris.min() < 0 or tris.max() >= len(verts):
        raise _err(folder, "target_geometry.json", "triangle indices out of range")
    return TargetGeometry(str(g.get("target", "")), ref, verts, tris)


def read_sync(folder: Path) -> pd.DataFrame | None:
    path = folder / "sync.csv"
    if not path.is_file():
        return None
    df = pd.read_csv(path)
    if list(df.columns) != ["t_vehicle_s", "t_mocap_s"] or len(df) == 0:
        raise _err(folder, "sync.csv", "expected columns t_vehicle_s,t_mocap_s and >= 1 row")
    if not np.isfinite(df.to_numpy(dtype=float)).all():
        raise _err(folder, "sync.csv", "non-numeric or blank cell")
    return df.astype(float)


def read_masks(folder: Path, frames: pd.Series, shape: tuple[int, int]) -> dict[int, np.ndarray]:
    """Masks of the listed frames that exist; a missing file is simply absent."""
    out = {}
    for fr in frames:
        name = f"masks/{int(fr):06d}.png"
        path = folder / name
        if not path.is_file():
            continue
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise _err(folder, name, "not a readable PNG")
        if img.shape[:2] != shape:
            raise _err(folder, name, f"mask is {img.shape[:2]}, calibration says {shape}")
        out[int(fr)] = (img.reshape(*shape, -1) != 0).any(axis=-1)
    return out


def read_log(folder: str | Path) -> HardwareLog:
    """Read and check one episode folder."""
    folder = Path(folder)
    if not folder.is_dir():
        raise HardwareLogError(f"{folder}: not a folder")
    manifest = read_manifest_row(folder)
    episode = read_episode_json(folder)
    raw_text = _require(folder, "planner_output.txt").read_text(encoding="utf-8")
    bodies = (episode["vehicle_rigid_body"], episode["target_rigid_body"])
    rate, tracks = read_motive_csv(_require(folder, "mocap.csv"), bodies)
    frames = read_frames(folder)
    calib = read_calibration(folder)
    geometry = read_geometry(folder)
    sync = read_sync(folder)
    if episode.get("clock_offset_s") is None and sync is None:
        raise _err(folder, "episode.json", "clock_offset_s is null and there is no sync.csv")
    masks = read_masks(folder, frames["frame"], (calib.height, calib.width))
    return HardwareLog(
        folder=folder,
        manifest=manifest,
        episode=episode,
        raw_text=raw_text,
        mocap_rate_hz=rate,
        vehicle=tracks[bodies[0]],
        target=tracks[bodies[1]],
        sync_events=sync,
        frames=frames,
        calibration=calib,
        geometry=geometry,
        masks=masks,
    )


# --- writing (the emulated twin and the tests use it) -------------------------------


def write_motive_csv(
    path: Path,
    take: str,
    rate_hz: float,
    t: np.ndarray,
    bodies: dict[str, tuple[np.ndarray, np.ndarray]],
) -> None:
    """Write a Motive-style CSV. `bodies[name] = (quat_xyzw (n,4), pos (n,3))`, NaN = occluded."""
    names = list(bodies)
    meta = [
        "Format Version", "1.23", "Take Name", take,
        "Capture Frame Rate", f"{rate_hz:.6f}", "Export Frame Rate", f"{rate_hz:.6f}",
        "Rotation Type", "Quaternion", "Length Units", "Meters", "Coordinate Space", "Global",
    ]  # fmt: skip
    types, nm, ids, kinds, axes = (
        ["", ""],
        ["", ""],
        ["", ""],
        ["", ""],
        ["Frame", "Time (Seconds)"],
    )
    for k, body in enumerate(names, start=1):
        types += ["Rigid Body"] * 7
        nm += [body] * 7
        ids += [str(k)] * 7
        kinds += ["Rotation"] * 4 + ["Position"] * 3
        axes += ["X", "Y", "Z", "W", "X", "Y", "Z"]
    lines = [",".join(meta), "", ",".join(types), ",".join(nm), ",".join(ids)]
    lines += [",".join(kinds), ",".join(axes)]
    # Python floats: numpy's per-scalar isfinite and formatting cost 3 s a batch; a
    # float32 value prints the same once widened, as numpy widens it to format it.
    columns = [np.concatenate([np.asarray(q, np.float64), np.asarray(p, np.float64)], 1)
               for q, p in (bodies[body] for body in names)]  # fmt: skip
    values = np.concatenate(columns, 1).tolist() if columns else [[] for _ in t]
    for i, (ti, row) in enumerate(zip(np.asarray(t, np.float64).tolist(), values, strict=True)):
        cells = [str(i), f"{ti:.6f}"]
        cells += ["" if not math.isfinite(v) else f"{v:.6f}" for v in row]
        lines.append(",".join(cells))
    write_text(path, "\n".join(lines) + "\n")


def write_manifest_row(folder: Path, row: dict[str, Any]) -> None:
    with atomic_path(folder / "manifest.csv") as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=MANIFEST_COLUMNS, lineterminator="\n")
            writer.writeheader()
            writer.writerow({k: "" if row.get(k) is None else row[k] for k in MANIFEST_COLUMNS})


def write_frames_csv(folder: Path, frames: pd.DataFrame) -> None:
    lines = ["frame,t_vehicle_s,status"]
    for fr, t, st in zip(frames["frame"], frames["t_vehicle_s"], frames["status"], strict=True):
        lines.append(f"{int(fr)},{t:.6f},{st}")
    write_text(folder / "camera_frames.csv", "\n".join(lines) + "\n")


def write_mask_png(folder: Path, frame: int, mask: np.ndarray) -> None:
    path = folder / "masks" / f"{int(frame):06d}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, suffix=".png") as tmp:
        if not cv2.imwrite(str(tmp), np.where(mask, 255, 0).astype(np.uint8)):
            raise OSError(f"cannot write {path}")


def write_static_files(
    folder: Path,
    manifest: dict[str, Any],
    episode: dict[str, Any],
    raw_text: str,
    calibration: Calibration,
    geometry: TargetGeometry,
    sync: pd.DataFrame | None = None,
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_manifest_row(folder, manifest)
    write_json(folder / "episode.json", {"format_version": FORMAT_VERSION, **episode})
    write_text(folder / "planner_output.txt", raw_text)
    write_json(folder / "calibration.json", calibration.as_json())
    write_json(folder / "target_geometry.json", geometry.as_json())
    if sync is not None:
        lines = ["t_vehicle_s,t_mocap_s"]
        lines += [
            f"{a:.6f},{b:.6f}" for a, b in zip(sync["t_vehicle_s"], sync["t_mocap_s"], strict=True)
        ]
        write_text(folder / "sync.csv", "\n".join(lines) + "\n")


@dataclass
class Recording:
    """One recording before it is written: what the emulated twin hands to a writer.

    `bodies[name] = (quat_xyzw (n,4), pos (n,3))` on the mocap times `mocap_t`
    (NaN = occluded); `masks` are the verified masks of the frames that have one;
    `images` the RGB camera frames that were kept (the twin keeps the first).
    """

    manifest: dict[str, Any]
    episode: dict[str, Any]
    raw_text: str
    calibration: Calibration
    geometry: TargetGeometry
    sync: pd.DataFrame | None
    mocap_rate_hz: float
    mocap_t: np.ndarray
    bodies: dict[str, tuple[np.ndarray, np.ndarray]]
    frames: pd.DataFrame  # frame, t_vehicle_s, status
    masks: dict[int, np.ndarray]
    images: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def episode_id(self) -> str:
        return self.manifest["episode_id"]


def write_side_files(folder: Path, rec: Recording, episode_extra: dict | None = None) -> None:
    """The files a folder and a bag recording share: manifest, episode, geometry, masks."""
    folder.mkdir(parents=True, exist_ok=True)
    write_manifest_row(folder, rec.manifest)
    episode = {"format_version": FORMAT_VERSION, **rec.episode, **(episode_extra or {})}
    write_json(folder / "episode.json", episode)
    write_json(folder / "target_geometry.json", rec.geometry.as_json())
    for frame, mask in rec.masks.items():
        write_mask_png(folder, frame, mask)


def write_folder(out: Path, rec: Recording) -> None:
    """Write `rec` as one log folder (this file's format) at `out`, atomically."""
    with atomic_dir(out) as tmp:
        write_static_files(
            tmp, rec.manifest, rec.episode, rec.raw_text, rec.calibration, rec.geometry, rec.sync
        )
        for frame, mask in rec.masks.items():
            write_mask_png(tmp, frame, mask)
        write_motive_csv(
            tmp / "mocap.csv", rec.manifest["pair_id"], rec.mocap_rate_hz, rec.mocap_t, rec.bodies
        )
        write_frames_csv(tmp, rec.frames)
        if rec.images:
            (tmp / "images").mkdir()
        for frame, rgb in rec.images.items():
            path = tmp / "images" / f"{int(frame):06d}.png"
            if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
                raise OSError(f"cannot write {path}")
