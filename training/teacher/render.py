#!/usr/bin/env python3
"""Teacher renderer: a Prot2Prot scene JSON -> Blender Cycles image in one of the
paper's styles (simple_surf, chalk, chalk_shadow), or an alpha mask (mask).

    python render.py --scene scene.json --style chalk --out out.png [--samples N] [--seed S]
    python render.py --scene scene.json --style chalk,chalk_shadow --out 'out-{style}.png'

Several styles in one call share one Blender process (saves ~1 s of start-up
per style); --stats then prints one JSON line per style, in order.

Geometry comes only from the scene JSON written by `prot2prot sketch --scene-out`,
so the render matches the sketch pixel for pixel. Atoms are a Geometry Nodes
point cloud (Cycles intersects true spheres, fast with Embree). Camera rays
see a white (1.0) world, so the denoiser also cleans the silhouette edges; a
small levels stretch then maps the background to exactly 255 (the paper's
ImageMagick step). The test-only "mask" style renders with a transparent film
and writes the coverage alpha.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scene import Scene, SceneError, load_scene  # noqa: E402
from styles import STYLES, Style, element_rgb  # noqa: E402


def _bpy():
    try:
        import bpy  # noqa: F401
    except ImportError:
        sys.exit("error: bpy is not importable; run training/setup.sh and use training/.venv/bin/python")
    return bpy


# ---------------------------------------------------------------- scene setup


def _setup_render(bpy, scene: Scene, style: Style, samples: int, seed: int, threads: int):
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    cy = sc.cycles
    cy.device = "CPU"
    cy.samples = samples
    cy.seed = seed
    cy.use_animated_seed = False
    cy.use_adaptive_sampling = style.adaptive_threshold > 0
    cy.adaptive_threshold = max(style.adaptive_threshold, 1e-4)
    cy.adaptive_min_samples = 0
    cy.use_denoising = style.denoise
    if style.denoise:
        cy.denoiser = "OPENIMAGEDENOISE"
        cy.denoising_input_passes = "RGB_ALBEDO_NORMAL"
        cy.denoising_prefilter = "ACCURATE"
        cy.denoising_quality = style.denoise_quality
    # Few bounces: diffuse-only scene, the look comes from direct light + AO.
    cy.max_bounces = style.max_bounces
    cy.diffuse_bounces = style.diffuse_bounces
    cy.glossy_bounces = style.glossy_bounces
    cy.transmission_bounces = 0
    cy.volume_bounces = 0
    cy.transparent_max_bounces = 0
    cy.caustics_reflective = False
    cy.caustics_refractive = False
    cy.use_light_tree = False  # only a handful of lights; the tree costs setup time
    cy.pixel_filter_type = style.pixel_filter
    cy.filter_width = style.filter_width
    r = sc.render
    full = scene.image_size + 2 * style.overscan_px
    r.resolution_x = full
    r.resolution_y = full
    r.resolution_percentage = 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1
    r.film_transparent = style.transparent
    r.use_persistent_data = False
    if threads > 0:
        r.threads_mode = "FIXED"
        r.threads = threads
    else:
        r.threads_mode = "AUTO"
    r.use_compositing = False
    r.use_sequencer = False
    # Scene linear out; the display transform (sRGB OETF) is applied in numpy.
    sc.view_settings.view_transform = "Standard"
    sc.view_settings.look = "None"
    sc.view_settings.exposure = 0.0
    sc.view_settings.gamma = 1.0
    r.image_settings.file_format = "OPEN_EXR"
    r.image_settings.color_mode = "RGBA"
    r.image_settings.color_depth = "32"
    r.image_settings.exr_codec = "ZIP"
    sc.unit_settings.system = "NONE"  # 1 Blender unit = 1 Å
    sc.unit_settings.scale_length = 1.0


def _setup_camera(bpy, scene: Scene, style: Style):
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "PERSP"
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.sensor_width = 36.0
    # Same focal length in pixels on an image enlarged by the overscan margin,
    # which is cropped off after denoising (OIDN darkens the outermost pixels).
    cam_data.lens = scene.focal_px / (scene.image_size + 2 * style.overscan_px) * 36.0
    cam_data.shift_x = cam_data.shift_y = 0.0
    cam_data.clip_start = 0.5
    cam_data.clip_end = 1e6
    focus = None
    if style.dof_strength > 0:
        # Focus on the nearest surface: always defined (the principal ray may miss
        # the molecule in panned views) and recoverable from the sketch's depth.
        focus = max(scene.nearest_surface(), 1.0)
        cam_data.dof.use_dof = True
        cam_data.dof.focus_distance = focus
        # Aperture radius proportional to the focus distance makes the blur a
        # function of relative depth (which the sketch's blue encodes), not of Å.
        aperture_radius = style.dof_strength * focus
        cam_data.dof.aperture_fstop = (cam_data.lens * 1e-3) / (2.0 * aperture_radius)
        cam_data.dof.aperture_blades = 0
    cam = bpy.data.objects.new("camera", cam_data)
    bpy.context.scene.collection.objects.link(cam)
    cam.location = (0.0, 0.0, 0.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)
    bpy.context.scene.camera = cam
    return focus


def _world_positions(scene: Scene) -> np.ndarray:
    # Camera space (x right, y down, z forward) -> Blender world with the camera
    # at the origin looking down -Z, +Y up.
    p = scene.xyz.copy()
    p[:, 1] *= -1.0
    p[:, 2] *= -1.0
    return p


def _atom_object(bpy, scene: Scene, style: Style, material):
    pos = _world_positions(scene)
    mesh = bpy.data.meshes.new("atoms")
    mesh.vertices.add(scene.n)
    mesh.vertices.foreach_set("co", pos.astype(np.float32).ravel())
    rad = mesh.attributes.new("radius", "FLOAT", "POINT")
    rad.data.foreach_set("value", scene.radius.astype(np.float32))
    col = mesh.attributes.new("atom_color", "FLOAT_COLOR", "POINT")
    rgb = np.array([element_rgb(e) for e in scene.element], dtype=np.float32)
    rgba = np.concatenate([rgb, np.ones((scene.n, 1), np.float32)], axis=1)
    col.data.foreach_set("color", rgba.ravel())
    mesh.update()
    obj = bpy.data.objects.new("atoms", mesh)
    bpy.context.scene.collection.objects.link(obj)

    # Geometry Nodes: vertices -> point cloud with per-point radius (true spheres in Cycles).
    ng = bpy.data.node_groups.new("atoms_to_points", "GeometryNodeTree")
    ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    n_in = ng.nodes.new("NodeGroupInput")
    n_out = ng.nodes.new("NodeGroupOutput")
    m2p = ng.nodes.new("GeometryNodeMeshToPoints")
    m2p.mode = "VERTICES"
    attr = ng.nodes.new("GeometryNodeInputNamedAttribute")
    attr.data_type = "FLOAT"
    attr.inputs["Name"].default_value = "radius"
    setmat = ng.nodes.new("GeometryNodeSetMaterial")
    setmat.inputs["Material"].default_value = material
    ng.links.new(n_in.outputs["Geometry"], m2p.inputs["Mesh"])
    ng.links.new(attr.outputs["Attribute"], m2p.inputs["Radius"])
    ng.links.new(m2p.outputs["Points"], setmat.inputs["Geometry"])
    ng.links.new(setmat.outputs["Geometry"], n_out.inputs["Geometry"])
    mod = obj.modifiers.new("atoms_to_points", "NODES")
    mod.node_group = ng
    return obj


def _atom_material(bpy, scene: Scene, style: Style, fog_range):
    mat = bpy.data.materials.new("atoms")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"

    if style.name == "mask":
        # Silhouette only: any flat emission, the alpha channel is what counts.
        em = nt.nodes.new("ShaderNodeEmission")
        nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
        return mat

    if style.element_colors:
        attr = nt.nodes.new("ShaderNodeAttribute")
        attr.attribute_type = "GEOMETRY"
        attr.attribute_name = "atom_color"
        base = attr.outputs["Color"]
    else:
        rgb = nt.nodes.new("ShaderNodeRGB")
        rgb.outputs["Color"].default_value = (*style.albedo, 1.0)
        base = rgb.outputs["Color"]

    # Ambient occlusion darkens the albedo in crevices (non-physical, as in the paper).
    ao = nt.nodes.new("ShaderNodeAmbientOcclusion")
    ao.samples = style.ao_samples
    ao.only_local = False
    ao.inputs["Distance"].default_value = style.ao_distance
    nt.links.new(base, ao.inputs["Color"])
    ao_mix = nt.nodes.new("ShaderNodeMix")
    ao_mix.data_type = "RGBA"
    ao_mix.blend_type = "MULTIPLY"
    ao_mix.inputs["Factor"].default_value = style.ao_strength
    nt.links.new(base, ao_mix.inputs["A"])
    ao_mix_b = nt.nodes.new("ShaderNodeMix")  # AO factor as a grey colour
    ao_mix_b.data_type = "RGBA"
    ao_mix_b.inputs["A"].default_value = (0, 0, 0, 1)
    ao_mix_b.inputs["B"].default_value = (1, 1, 1, 1)
    nt.links.new(ao.outputs["AO"], ao_mix_b.inputs["Factor"])
    nt.links.new(ao_mix_b.outputs["Result"], ao_mix.inputs["B"])

    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(ao_mix.outputs["Result"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = style.roughness
    bsdf.inputs["Specular IOR Level"].default_value = style.specular
    bsdf.inputs["Coat Weight"].default_value = 0.0
    bsdf.inputs["Coat Roughness"].default_value = 1.0
    bsdf.inputs["Subsurface Weight"].default_value = 0.0
    surf = bsdf.outputs["BSDF"]

    if style.fog_strength > 0:
        # Fade-to-white fog seen only by camera rays: white emission mixed in by
        # view distance, so it is blurred by DoF like the surface itself.
        d0, d1 = fog_range
        cam = nt.nodes.new("ShaderNodeCameraData")
        mr = nt.nodes.new("ShaderNodeMapRange")
        mr.clamp = True
        mr.inputs["From Min"].default_value = d0
        mr.inputs["From Max"].default_value = d1
        mr.inputs["To Min"].default_value = 0.0
        mr.inputs["To Max"].default_value = 1.0
        nt.links.new(cam.outputs["View Distance"], mr.inputs["Value"])
        pw = nt.nodes.new("ShaderNodeMath")
        pw.operation = "POWER"
        pw.inputs[1].default_value = style.fog_gamma
        nt.links.new(mr.outputs["Result"], pw.inputs[0])
        scale = nt.nodes.new("ShaderNodeMath")
        scale.operation = "MULTIPLY"
        scale.inputs[1].default_value = style.fog_strength
        nt.links.new(pw.outputs["Value"], scale.inputs[0])
        lp = nt.nodes.new("ShaderNodeLightPath")
        only_cam = nt.nodes.new("ShaderNodeMath")
        only_cam.operation = "MULTIPLY"
        nt.links.new(scale.outputs["Value"], only_cam.inputs[0])
        nt.links.new(lp.outputs["Is Camera Ray"], only_cam.inputs[1])
        white = nt.nodes.new("ShaderNodeEmission")
        white.inputs["Color"].default_value = (1, 1, 1, 1)
        white.inputs["Strength"].default_value = 1.0
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(only_cam.outputs["Value"], mix.inputs["Fac"])
        nt.links.new(surf, mix.inputs[1])
        nt.links.new(white.outputs["Emission"], mix.inputs[2])
        surf = mix.outputs["Shader"]
    nt.links.new(surf, out.inputs["Surface"])
    return mat


def _hdri_path(name: str) -> Path:
    import bpy

    base = Path(bpy.utils.system_resource("DATAFILES")) / "studiolights" / "world"
    p = base / f"{name}.exr"
    if not p.is_file():
        avail = sorted(x.stem for x in base.glob("*.exr")) if base.is_dir() else []
        raise SystemExit(f"error: studio-light HDRI {p} not found (available: {avail})")
    return p


def _setup_world(bpy, style: Style):
    world = bpy.data.worlds.new("world")
    bpy.context.scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputWorld")
    bg = nt.nodes.new("ShaderNodeBackground")
    bg.inputs["Strength"].default_value = style.world_strength
    if style.hdri:
        env = nt.nodes.new("ShaderNodeTexEnvironment")
        env.image = bpy.data.images.load(str(_hdri_path(style.hdri)), check_existing=True)
        tc = nt.nodes.new("ShaderNodeTexCoord")
        mp = nt.nodes.new("ShaderNodeMapping")
        # Blender environments are Z-up; our camera looks down -Z with +Y up, so
        # tilt the map by 90° about X to put its sky above the image.
        mp.inputs["Rotation"].default_value = (math.radians(90.0), 0.0, math.radians(style.hdri_rotation))
        nt.links.new(tc.outputs["Generated"], mp.inputs["Vector"])
        nt.links.new(mp.outputs["Vector"], env.inputs["Vector"])
        nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    else:
        bg.inputs["Color"].default_value = (*style.world_color, 1.0)
    light = bg.outputs["Background"]
    if not style.transparent:
        # The camera sees plain white (radiance 1.0 = sRGB 255); everything else
        # is lit by the HDRI / ambient. Rendering the white in-camera lets the
        # denoiser clean the (DoF-blurred) silhouette edges, which it cannot do
        # for an alpha channel.
        white = nt.nodes.new("ShaderNodeBackground")
        white.inputs["Color"].default_value = (1, 1, 1, 1)
        white.inputs["Strength"].default_value = 1.0
        lp = nt.nodes.new("ShaderNodeLightPath")
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(lp.outputs["Is Camera Ray"], mix.inputs["Fac"])
        nt.links.new(light, mix.inputs[1])
        nt.links.new(white.outputs["Background"], mix.inputs[2])
        light = mix.outputs["Shader"]
    nt.links.new(light, out.inputs["Surface"])
    world.cycles.sampling_method = "MANUAL"
    world.cycles.sample_map_resolution = 256  # smooth studio HDRIs need no finer importance map


def _bounds(scene: Scene):
    pos = _world_positions(scene)
    lo = (pos - scene.radius[:, None]).min(axis=0)
    hi = (pos + scene.radius[:, None]).max(axis=0)
    centre = (lo + hi) / 2
    extent = float(np.linalg.norm(hi - lo) / 2)
    return lo, hi, centre, max(extent, 2.0)


def _setup_lights(bpy, style: Style):
    """Studio key/fill/rim lights as soft sun lamps (area lights at infinity).

    Suns make the lighting independent of molecule size and distance, and they
    light the chalk_shadow floor uniformly, so it is white everywhere but in
    the molecule's shadow.
    """
    for i, (direction, angle_deg, strength) in enumerate(style.lights):
        d = np.asarray(direction, dtype=np.float64)
        d /= np.linalg.norm(d)
        ld = bpy.data.lights.new(f"light{i}", "SUN")
        ld.energy = strength
        ld.angle = math.radians(angle_deg)
        ld.use_shadow = True
        lo = bpy.data.objects.new(f"light{i}", ld)
        bpy.context.scene.collection.objects.link(lo)
        # Suns shine along their local -Z: point it from `direction` to the scene.
        lo.rotation_euler = _look_rotation(-d)


def _look_rotation(forward: np.ndarray):
    from mathutils import Vector

    return Vector(tuple(forward)).to_track_quat("-Z", "Y").to_euler()


def _setup_floor(bpy, scene: Scene, style: Style):
    """A white floor under the molecule (image-down = camera +y = world -y).

    Its material adds a camera-only white emission to a white diffuse, so the
    sun-lit floor is over-exposed to pure white (>= 1.0 before the levels
    clip) while the molecule's shadow, which only the fill lights and the sky
    reach, stays grey. The emission is hidden from indirect rays so it does not
    light the molecule from below.
    """
    lo, hi, centre, extent = _bounds(scene)
    y_floor = lo[1] - style.floor_gap * extent
    if y_floor >= 0.0:
        # The camera (world y = 0) is at or below the floor, which would hide the
        # molecule above it: no floor, as the service draws it (src/floor.rs).
        return None
    h = 1e5  # effectively infinite: the horizon stays white too
    mesh = bpy.data.meshes.new("floor")
    verts = [(-h, y_floor, -h), (h, y_floor, -h), (h, y_floor, h), (-h, y_floor, h)]
    mesh.from_pydata(verts, [], [(0, 3, 2, 1)])  # normal +Y
    mesh.update()
    obj = bpy.data.objects.new("floor", mesh)
    bpy.context.scene.collection.objects.link(obj)
    mat = bpy.data.materials.new("floor")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diff = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diff.inputs["Color"].default_value = (*style.floor_albedo, 1.0)
    diff.inputs["Roughness"].default_value = 1.0
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (1, 1, 1, 1)
    lp = nt.nodes.new("ShaderNodeLightPath")
    strength = nt.nodes.new("ShaderNodeMath")
    strength.operation = "MULTIPLY"
    strength.inputs[1].default_value = style.floor_emission
    nt.links.new(lp.outputs["Is Camera Ray"], strength.inputs[0])
    nt.links.new(strength.outputs["Value"], em.inputs["Strength"])
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(diff.outputs["BSDF"], add.inputs[0])
    nt.links.new(em.outputs["Emission"], add.inputs[1])
    nt.links.new(add.outputs["Shader"], out.inputs["Surface"])
    obj.data.materials.append(mat)
    # The floor only receives shadows: hidden from the molecule's bounce and
    # glossy rays, so the molecule is lit exactly as in `chalk`.
    obj.visible_diffuse = False
    obj.visible_glossy = False
    obj.visible_transmission = False
    obj.visible_volume_scatter = False
    return y_floor


# ------------------------------------------------------------ post-processing


def _read_exr_rgba(bpy, path: str, size: int) -> np.ndarray:
    img = bpy.data.images.load(path, check_existing=False)
    img.alpha_mode = "CHANNEL_PACKED"  # raw values as Cycles wrote them (premultiplied)
    img.colorspace_settings.is_data = True
    buf = np.empty(size * size * 4, dtype=np.float32)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    # Blender images are bottom-up; flip to top-down rows.
    return buf.reshape(size, size, 4)[::-1].copy()


def _srgb_encode(lin: np.ndarray) -> np.ndarray:
    lin = np.clip(lin, 0.0, 1.0)
    return np.where(lin <= 0.0031308, lin * 12.92, 1.055 * np.power(lin, 1 / 2.4) - 0.055)


def composite_over_white(rgba: np.ndarray, white_level: float) -> np.ndarray:
    """Linear RGBA -> 8-bit sRGB on white, with the paper's levels step.

    Opaque renders already have a white (1.0) background; `white_level` < 1
    stretches levels slightly so denoiser ripple on the background still maps
    to exactly 255. Transparent renders (premultiplied) are put over white.
    """
    rgb = rgba[..., :3] + (1.0 - np.clip(rgba[..., 3:4], 0.0, 1.0))
    rgb = rgb / white_level
    return np.round(_srgb_encode(rgb) * 255.0).astype(np.uint8)


def _save_png(arr: np.ndarray, path: str):
    from PIL import Image

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    mode = "L" if arr.ndim == 2 else "RGB"
    Image.fromarray(arr, mode).save(path, optimize=False, compress_level=6)


# ----------------------------------------------------------------------- main


def render(scene: Scene, style: Style, out: str, samples: int | None = None, seed: int = 0,
           threads: int = 0) -> dict:
    bpy = _bpy()
    t0 = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    samples = samples if samples is not None else style.samples
    _setup_render(bpy, scene, style, samples, seed, threads)
    focus = _setup_camera(bpy, scene, style)
    d_near = scene.nearest_surface()
    fog_range = (d_near, d_near + max(scene.d_max - d_near, style.fog_min_span))
    mat = _atom_material(bpy, scene, style, fog_range)
    _atom_object(bpy, scene, style, mat)
    _setup_world(bpy, style)
    if style.lights:
        _setup_lights(bpy, style)
    y_floor = _setup_floor(bpy, scene, style) if style.floor else None

    with tempfile.TemporaryDirectory(prefix="p2p_render_") as tmp:
        exr = os.path.join(tmp, "render.exr")
        bpy.context.scene.render.filepath = exr
        t1 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        t2 = time.perf_counter()
        if not os.path.isfile(exr):
            raise RuntimeError("Cycles finished without writing an image (see Blender output above)")
        m = style.overscan_px
        rgba = _read_exr_rgba(bpy, exr, scene.image_size + 2 * m)
        rgba = rgba[m:m + scene.image_size, m:m + scene.image_size]

    alpha = np.clip(rgba[..., 3], 0.0, 1.0)
    if style.name == "mask":
        _save_png(np.round(alpha * 255).astype(np.uint8), out)
    else:
        _save_png(composite_over_white(rgba, style.white_level), out)
    t3 = time.perf_counter()
    return {
        "style": style.name, "size": scene.image_size, "samples": samples, "seed": seed,
        "atoms": scene.n, "focus_distance": focus, "fog_range": list(fog_range), "floor_y": y_floor,
        "setup_s": round(t1 - t0, 3), "render_s": round(t2 - t1, 3), "post_s": round(t3 - t2, 3),
        "total_s": round(t3 - t0, 3),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", required=True, help="scene JSON from `prot2prot sketch --scene-out`")
    ap.add_argument("--style", required=True,
                    help=f"one of {', '.join(sorted(STYLES))}, or several separated by commas")
    ap.add_argument("--out", required=True,
                    help="output PNG (RGB on white; grey alpha for --style mask); with several styles it must "
                         "contain {style}")
    ap.add_argument("--samples", type=int, default=None, help="Cycles samples (default: per style)")
    ap.add_argument("--seed", type=int, default=0, help="Cycles sampling seed (default 0)")
    ap.add_argument("--threads", type=int, default=0, help="render threads (0 = all cores)")
    ap.add_argument("--quiet", action="store_true", help="silence Blender's own log")
    ap.add_argument("--stats", action="store_true", help="print timing/settings as one JSON line per style")
    a = ap.parse_args(argv)
    if a.samples is not None and a.samples < 1:
        ap.error("--samples must be >= 1")
    styles = [s for s in a.style.split(",") if s]
    unknown = [s for s in styles if s not in STYLES]
    if not styles or unknown:
        ap.error(f"--style: unknown style {', '.join(unknown) or '(none)'}; choose from {', '.join(sorted(STYLES))}")
    if len(styles) > 1 and "{style}" not in a.out:
        ap.error("--out must contain {style} when several styles are rendered")
    try:
        scene = load_scene(a.scene)
    except SceneError as e:
        sys.exit(f"error: {e}")
    for name in styles:
        out = a.out.replace("{style}", name)
        if a.quiet:
            # Blender logs from C; redirect fd 1 while rendering, keep our own stdout.
            saved = os.dup(1)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            try:
                info = render(scene, STYLES[name], out, a.samples, a.seed, a.threads)
            finally:
                sys.stdout.flush()
                os.dup2(saved, 1)
                os.close(devnull)
                os.close(saved)
        else:
            info = render(scene, STYLES[name], out, a.samples, a.seed, a.threads)
        if a.stats:
            print(json.dumps(info), flush=True)


if __name__ == "__main__":
    main()
