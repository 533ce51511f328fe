"""Render-style parameters for the teacher renderer.

Tuned by eye against the paper's descriptions (Simple Surface, Chalky, Chalky
Shadow) and for speed on CPU: few samples, adaptive sampling, OIDN denoising,
shallow light paths.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

# The chalk styles' studio rig (sun lamps, floor, sky, levels), shared with the
# service, which draws chalk_shadow's floor shadow from it (src/floor.rs).
STUDIO_RIG = Path(__file__).resolve().parents[2] / "src" / "studio.json"
_RIG = json.loads(STUDIO_RIG.read_text())


def _srgb_to_linear(c: float) -> float:
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _lin(r: int, g: int, b: int) -> tuple[float, float, float]:
    return (_srgb_to_linear(r / 255), _srgb_to_linear(g / 255), _srgb_to_linear(b / 255))


# Simple Surface element colours (sRGB picks, converted to linear albedo).
ELEMENT_COLORS = {
    "C": _lin(200, 200, 205),  # light silver
    "O": _lin(225, 40, 35),  # red
    "N": _lin(45, 85, 230),  # blue
    "S": _lin(235, 205, 40),  # yellow
    "SE": _lin(235, 170, 40),
    "H": _lin(245, 245, 245),  # white
    "P": _lin(245, 135, 25),  # orange
}
OTHER_COLOR = _lin(150, 150, 150)  # neutral grey for every other element


def element_rgb(element: str) -> tuple[float, float, float]:
    return ELEMENT_COLORS.get(element.upper(), OTHER_COLOR)


@dataclass(frozen=True)
class Style:
    name: str
    samples: int = 12
    adaptive_threshold: float = 0.03
    denoise: bool = True
    denoise_quality: str = "BALANCED"  # OIDN: HIGH, BALANCED or FAST
    overscan_px: int = 8  # rendered margin, cropped after denoising (OIDN border artefacts)
    max_bounces: int = 3
    diffuse_bounces: int = 2
    glossy_bounces: int = 1
    pixel_filter: str = "BLACKMAN_HARRIS"
    filter_width: float = 1.5
    # material
    element_colors: bool = False
    albedo: tuple[float, float, float] = (0.8, 0.8, 0.8)
    roughness: float = 0.5
    specular: float = 0.5
    ao_distance: float = 4.0  # Å
    ao_strength: float = 0.6
    ao_samples: int = 2
    # fog: white mixed in from the nearest surface to the farthest atom
    fog_strength: float = 0.0
    fog_gamma: float = 1.0
    # Å, keeps shallow scenes from fogging over a few Å; sketch version p2p-near-1's depth
    # span has the same floor (src/sketch/encoding.rs NEAR_MIN_SPAN): change both or neither
    fog_min_span: float = 40.0
    # depth of field: aperture radius = dof_strength * focus distance
    dof_strength: float = 0.0
    # lighting
    hdri: str | None = None
    hdri_rotation: float = 0.0
    world_strength: float = 1.0
    world_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    lights: tuple = field(default_factory=tuple)  # see STUDIO_LIGHTS
    floor: bool = False
    floor_gap: float = _RIG["floor_gap"]  # fraction of the bounding radius between atoms and floor
    floor_albedo: tuple[float, float, float] = (_RIG["floor_albedo"],) * 3
    floor_emission: float = _RIG["floor_emission"]  # camera-only white added to the floor (see _setup_floor)
    transparent: bool = False  # transparent film (alpha) instead of an in-camera white background
    white_level: float = _RIG["white_level"]  # linear value mapped to 255 (levels step)


# Sun lamps: (direction the light comes from, in Blender world [x right, y up,
# z towards the camera]; angular diameter in degrees (softness); strength):
# key (upper left, in front), fill (right), rim (behind).
STUDIO_LIGHTS = tuple((tuple(lt["from"]), lt["angle_deg"], lt["strength"]) for lt in _RIG["lights"])

STYLES = {
    "simple_surf": Style(
        name="simple_surf",
        element_colors=True,
        roughness=0.45,
        specular=0.4,
        ao_distance=4.0,
        ao_strength=0.7,
        fog_strength=0.5,
        fog_gamma=1.0,
        dof_strength=0.003,
        hdri="studio",
        world_strength=1.0,
    ),
    "chalk": Style(
        name="chalk",
        albedo=(0.85, 0.85, 0.85),
        roughness=1.0,
        specular=0.0,
        ao_distance=4.0,
        ao_strength=0.7,
        fog_strength=0.45,
        dof_strength=0.003,
        world_strength=_RIG["chalk_world_strength"],
        lights=STUDIO_LIGHTS,
    ),
    # Test-only: coverage alpha of the atoms, no lighting, no DoF/fog. A narrow
    # box filter makes alpha the true pixel coverage, comparable to the sketch.
    "mask": Style(
        name="mask",
        samples=64,
        adaptive_threshold=0.0,
        denoise=False,
        overscan_px=0,
        max_bounces=0,
        diffuse_bounces=0,
        glossy_bounces=0,
        pixel_filter="BOX",
        filter_width=1.0,
        transparent=True,
        white_level=1.0,
    ),
}

# Chalky Shadow is Chalky plus the shadow-catching white floor, by construction.
STYLES["chalk_shadow"] = replace(STYLES["chalk"], name="chalk_shadow", floor=True)
