"""Reading and checking the sketch CLI's scene JSON (format "prot2prot-scene", v1).

The scene JSON is the only source of geometry for the teacher renders, so the
render and the sketch it is paired with cannot drift apart. Everything here is
plain numpy (no bpy) so the tests and the dataset tools can use it too.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SCENE_FORMAT = "prot2prot-scene"
SUPPORTED_VERSIONS = (1,)


class SceneError(ValueError):
    """The scene JSON is missing fields or is inconsistent."""


@dataclass(frozen=True)
class Scene:
    image_size: int
    focal_px: float
    principal_point: tuple[float, float]
    d_max: float
    xyz: np.ndarray  # (n, 3) camera space, Å: x right, y down, z forward
    radius: np.ndarray  # (n,) van der Waals radii, Å
    element: list[str]  # (n,) upper-case element symbols
    raw: dict

    @property
    def n(self) -> int:
        return len(self.radius)

    def project(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous pixel centre (u, v) and disc radius in pixels, as the sketch draws them."""
        x, y, z = self.xyz.T
        cu, cv = self.principal_point
        u = x / z * self.focal_px + cu
        v = y / z * self.focal_px + cv
        return u, v, self.radius / z * self.focal_px

    def nearest_surface(self) -> float:
        """Smallest camera-to-surface distance over all atoms (Å)."""
        return float(np.min(np.linalg.norm(self.xyz, axis=1) - self.radius))


def _require(d: dict, key: str, where: str):
    if key not in d:
        raise SceneError(f"scene JSON: missing '{key}' in {where}")
    return d[key]


def load_scene(path: str | Path) -> Scene:
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except FileNotFoundError:
        raise SceneError(f"scene JSON not found: {path}") from None
    except json.JSONDecodeError as e:
        raise SceneError(f"scene JSON {path} is not valid JSON: {e}") from None
    return scene_from_dict(raw, str(path))


def scene_from_dict(raw: dict, where: str = "scene") -> Scene:
    fmt = raw.get("format")
    if fmt != SCENE_FORMAT:
        raise SceneError(f"{where}: format is {fmt!r}, expected {SCENE_FORMAT!r}")
    ver = raw.get("version")
    if ver not in SUPPORTED_VERSIONS:
        raise SceneError(f"{where}: unsupported scene version {ver!r} (supported: {SUPPORTED_VERSIONS})")
    size = int(_require(raw, "image_size", where))
    focal = float(_require(raw, "focal_px", where))
    pp = _require(raw, "principal_point", where)
    d_max = float(_require(raw, "d_max", where))
    atoms = _require(raw, "atoms", where)
    cols = {k: _require(atoms, k, f"{where} atoms") for k in ("x", "y", "z", "radius", "element")}
    n = len(cols["x"])
    if any(len(v) != n for v in cols.values()):
        raise SceneError(f"{where}: atom arrays have different lengths: " + ", ".join(f"{k}={len(v)}" for k, v in cols.items()))
    if n == 0:
        raise SceneError(f"{where}: no atoms drawn (empty scene); nothing to render")
    if size <= 0 or focal <= 0:
        raise SceneError(f"{where}: image_size ({size}) and focal_px ({focal}) must be positive")
    if abs(pp[0] - size / 2) > 1e-6 or abs(pp[1] - size / 2) > 1e-6:
        raise SceneError(f"{where}: principal_point {pp} is not the image centre; v1 renderer assumes no lens shift")
    xyz = np.stack([np.asarray(cols[k], dtype=np.float64) for k in ("x", "y", "z")], axis=1)
    radius = np.asarray(cols["radius"], dtype=np.float64)
    if not np.all(np.isfinite(xyz)) or not np.all(np.isfinite(radius)):
        raise SceneError(f"{where}: non-finite atom coordinates or radii")
    if np.any(xyz[:, 2] <= 0):
        raise SceneError(f"{where}: atoms at or behind the camera (z <= 0)")
    if np.any(radius <= 0):
        raise SceneError(f"{where}: non-positive atom radius")
    element = [str(e).strip().upper() for e in cols["element"]]
    return Scene(size, focal, (float(pp[0]), float(pp[1])), d_max, xyz, radius, element, raw)
