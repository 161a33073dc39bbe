#!/usr/bin/env python3
"""Translate a glint TOML scene into the equivalent Mitsuba 3 scene dictionary.

glint's scene format (issue 2, issue 3, docs/scene-format.md) describes a Whitted /
distribution ray tracer with Phong-style shading; Mitsuba 3 is a physically based renderer.
This module maps one onto the other as closely as the two models allow, so that
scripts/bench_mitsuba.py can time both on the same scene, and says (as warnings, and in
docs/bench-mitsuba-notes.md) where they differ.

Mapping (glint -> Mitsuba 3):

  [render] width/height    -> hdrfilm width/height, pixel_format rgb
  [render] spp             -> sampler sample_count (independent by default, or stratified, ...)
  [render] filter          -> film rfilter: box, tent, gaussian, mitchell (widths differ, warned)
  [camera]                 -> perspective (fov_axis = "y", look_at); aperture > 0 -> thinlens
  quad corner/edge1/edge2  -> rectangle with to_world mapping [-1,1]^2 onto the parallelogram,
                              its normal along edge1 x edge2
  sphere                   -> sphere center/radius
  box min/max              -> cube with to_world scaling [-1,1]^3 onto the box
  triangle                 -> a one-triangle OBJ (face normal)
  plane                    -> a rectangle 2e4 units across (Mitsuba has no infinite plane)
  mesh file = ...          -> obj / ply shape (a .ply.gz is decompressed to a temporary file)
  material kd              -> diffuse, reflectance kd
  material ks, shininess   -> roughplastic with Beckmann alpha = sqrt(2 / (shininess + 2))
                              (an approximation: glint's Blinn-Phong lobe is not Fresnel-weighted)
  material km              -> conductor (material "none" = a perfect mirror) scaled by km;
                              with gloss > 0 a roughconductor, GGX alpha = gloss_to_alpha(gloss)
  material kt, ior         -> dielectric int_ior = ior, reflectance and transmittance scaled by kt;
                              with gloss > 0 a roughdielectric
  several of kd/ks, km, kt -> blendbsdf nested so that the sum is exactly
                              kd*diffuse + km*mirror + kt*dielectric (linear in each coefficient)
  non-transmissive BSDFs   -> wrapped in twosided (glint lights quads and triangles from both sides)
  light rect               -> rectangle + area emitter (one-sided, towards edge1 x edge2)
  light disk               -> disk + area emitter (towards normal)
  light sphere             -> sphere + area emitter
  light point              -> point, intensity = color * intensity
  light directional        -> directional, irradiance = color * intensity
  [render] background      -> constant emitter (if not black; Mitsuba then also lights with it)
  [render] ambient         -> nothing (Mitsuba has no ambient term; warned when not zero)

Brightness: glint's diffuse term is kd * E (the irradiance E, no 1/pi), Mitsuba's diffuse BRDF is
kd / pi. Every emitter is therefore scaled by `emitter_scale` (pi by default), so diffuse and
glossy surfaces come out equally bright in both renderers; a directly visible emitter is then pi
times brighter in Mitsuba than in glint (it is far above 1 and clipped in a PNG anyway).

Usage as a script (renders once with Mitsuba and writes the image):

  python3 scripts/mitsuba_scene.py examples/cornell.toml -o bench-out/cornell-mitsuba.png
  python3 scripts/mitsuba_scene.py examples/cornell.toml --variant llvm_ad_rgb --integrator path
  python3 scripts/mitsuba_scene.py examples/cornell.toml --print-dict
"""

from __future__ import annotations

import argparse
import gzip
import math
import os
import shutil
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# Defaults of glint's [render] keys. Issue 2 says every key has one but names only some;
# these follow the examples and must follow docs/scene-format.md once it exists.
RENDER_DEFAULTS: dict[str, Any] = {
    "width": 640,
    "height": 480,
    "spp": 1,
    "max_depth": 8,
    "background": [0.0, 0.0, 0.0],
    "ambient": [0.0, 0.0, 0.0],
    "glossy_samples": 1,
    "filter": "box",
    "seed": 0,
}

# Mitsuba integrators this module can set up; see `integrator_dict`.
INTEGRATORS = ("direct", "path", "whitted")

# Mitsuba reconstruction filters for glint's `filter` key.
FILTERS = {"box": "box", "tent": "tent", "gaussian": "gaussian", "mitchell": "mitchell"}

# Half the side of the square that stands in for an infinite plane.
PLANE_HALF_SIZE = 1.0e4


class SceneConversionError(ValueError):
    """A glint scene that this module cannot translate (bad or unsupported content)."""


@dataclass
class Conversion:
    """The Mitsuba scene dictionary for one glint scene, and what the translation noticed."""

    scene_dict: dict[str, Any]
    """Ready for `mi.load_dict`; built for the Mitsuba variant active at conversion time."""
    width: int
    height: int
    spp: int
    integrator: str
    emitter_samples: int
    """Light samples per shading point given to Mitsuba's `direct` integrator."""
    warnings: list[str] = field(default_factory=list)
    """Every place where the Mitsuba scene is not equivalent to the glint one."""
    temp_dir: tempfile.TemporaryDirectory | None = None
    """Holds generated mesh files; must outlive `mi.load_dict`."""


# ---------------------------------------------------------------------------------------------
# Small vector helpers (lists of three floats; this runs once per scene, not per ray).


def _vec3(value: Any, where: str) -> list[float]:
    if not (isinstance(value, list) and len(value) == 3):
        raise SceneConversionError(f"{where}: expected an array of 3 numbers, got {value!r}")
    out = []
    for component in value:
        if isinstance(component, bool) or not isinstance(component, (int, float)):
            raise SceneConversionError(f"{where}: expected numbers, got {value!r}")
        if not math.isfinite(component):
            raise SceneConversionError(f"{where}: non-finite number in {value!r}")
        out.append(float(component))
    return out


def _add(a: list[float], b: list[float]) -> list[float]:
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def _sub(a: list[float], b: list[float]) -> list[float]:
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def _scale(a: list[float], s: float) -> list[float]:
    return [a[0] * s, a[1] * s, a[2] * s]


def _dot(a: list[float], b: list[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: list[float], b: list[float]) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _length(a: list[float]) -> float:
    return math.sqrt(_dot(a, a))


def _normalize(a: list[float], where: str) -> list[float]:
    length = _length(a)
    if length == 0.0:
        raise SceneConversionError(f"{where}: zero-length vector")
    return _scale(a, 1.0 / length)


def _orthonormal_basis(n: list[float]) -> tuple[list[float], list[float]]:
    """Two unit vectors t, b with (t, b, n) right-handed (Duff et al. 2017)."""
    sign = 1.0 if n[2] >= 0.0 else -1.0
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    tangent = [1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]]
    bitangent = [b, sign + n[1] * n[1] * a, -n[1]]
    return tangent, bitangent


def _max_component(c: list[float]) -> float:
    return max(c)


def _is_black(c: list[float]) -> bool:
    return all(component == 0.0 for component in c)


# ---------------------------------------------------------------------------------------------
# Reading glint scenes.


def read_glint_scene(path: str | os.PathLike) -> dict[str, Any]:
    """Parse a glint scene file with Python's own TOML reader (no validation beyond TOML)."""
    with open(path, "rb") as handle:
        return tomllib.load(handle)


def render_settings(scene: dict[str, Any]) -> dict[str, Any]:
    """The scene's [render] table with glint's defaults filled in."""
    settings = dict(RENDER_DEFAULTS)
    settings.update(scene.get("render", {}))
    return settings


def gloss_to_alpha(gloss: float) -> float:
    """GGX roughness alpha standing in for glint's `gloss` (0 = perfect mirror).

    Provisional one-to-one mapping: glint's glossy lobe (issue 3) is documented in
    docs/scene-format.md by its authors; replace this when the lobe is fixed, so that the
    two blurs have the same angular width. Clamped to Mitsuba's sensible range.
    """
    return min(max(gloss, 1.0e-3), 1.0)


def shininess_to_alpha(shininess: float) -> float:
    """Beckmann alpha whose lobe matches a Blinn-Phong exponent (Walter et al. 2007)."""
    return math.sqrt(2.0 / (shininess + 2.0))


# ---------------------------------------------------------------------------------------------
# Building the Mitsuba dictionary. Every function below needs `mi` with a variant set.


def _mitsuba():
    import mitsuba as mi

    if mi.variant() is None:
        raise RuntimeError("call mitsuba.set_variant(...) before converting a scene")
    return mi


def _matrix_transform(columns: list[list[float]], translation: list[float]):
    """A to_world transform whose 3x3 part has the given columns, plus a translation."""
    mi = _mitsuba()
    c0, c1, c2 = columns
    return mi.ScalarTransform4f(
        [
            [c0[0], c1[0], c2[0], translation[0]],
            [c0[1], c1[1], c2[1], translation[1]],
            [c0[2], c1[2], c2[2], translation[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def parallelogram_to_world(corner: list[float], edge1: list[float], edge2: list[float], where: str):
    """Map Mitsuba's rectangle ([-1,1]^2 at z = 0, normal +z) onto corner + s*edge1 + t*edge2.

    The third column is the unit normal edge1 x edge2, so Mitsuba's shading normal (carried by
    the inverse transpose) points the same way as glint's geometric normal of the quad.
    """
    normal = _cross(edge1, edge2)
    if _length(normal) <= 0.0:
        raise SceneConversionError(f"{where}: edge1 and edge2 span no area")
    normal = _normalize(normal, where)
    center = _add(corner, _scale(_add(edge1, edge2), 0.5))
    return _matrix_transform([_scale(edge1, 0.5), _scale(edge2, 0.5), normal], center)


def disk_to_world(center: list[float], normal: list[float], radius: float, where: str):
    """Map Mitsuba's unit disk (at z = 0, normal +z) onto a disk of `radius` facing `normal`."""
    n = _normalize(normal, where)
    tangent, bitangent = _orthonormal_basis(n)
    return _matrix_transform([_scale(tangent, radius), _scale(bitangent, radius), n], center)


def box_to_world(box_min: list[float], box_max: list[float], where: str):
    """Map Mitsuba's cube [-1,1]^3 onto the axis-aligned box [min, max]."""
    half = _scale(_sub(box_max, box_min), 0.5)
    if min(half) <= 0.0:
        raise SceneConversionError(f"{where}: max must exceed min on every axis")
    center = _scale(_add(box_min, box_max), 0.5)
    return _matrix_transform([[half[0], 0, 0], [0, half[1], 0], [0, 0, half[2]]], center)


def _rgb(c: list[float]) -> dict[str, Any]:
    return {"type": "rgb", "value": c}


def material_bsdf(name: str, material: dict[str, Any], warnings: list[str]) -> dict[str, Any]:
    """The Mitsuba BSDF for one glint material (see the module doc for the mapping)."""
    where = f"materials.{name}"
    kd = _vec3(material.get("kd", [0, 0, 0]), f"{where}.kd")
    ks = _vec3(material.get("ks", [0, 0, 0]), f"{where}.ks")
    km = _vec3(material.get("km", [0, 0, 0]), f"{where}.km")
    kt = _vec3(material.get("kt", [0, 0, 0]), f"{where}.kt")
    ior = float(material.get("ior", 1.5))
    shininess = float(material.get("shininess", 32))
    gloss = float(material.get("gloss", 0.0))
    known = {"kd", "ks", "ka", "km", "kt", "ior", "shininess", "gloss"}
    for key in material:
        if key not in known:
            warnings.append(f"{where}.{key}: not translated to Mitsuba")
    if "ka" in material:
        warnings.append(f"{where}.ka: Mitsuba has no ambient term")

    # For each non-zero part: its weight (largest coefficient) and a function building the
    # Mitsuba BSDF with the part's coefficients multiplied by a factor (see the blend below).
    parts: list[tuple[float, Callable[[float], dict[str, Any]]]] = []

    if not _is_black(ks):
        alpha = shininess_to_alpha(shininess)
        warnings.append(
            f"{where}: Blinn-Phong ks/shininess approximated by roughplastic "
            f"(Beckmann alpha {alpha:.3f}, Fresnel-weighted, not glint's unnormalised lobe)"
        )
        parts.append(
            (
                _max_component(kd) + _max_component(ks),
                lambda factor: {
                    "type": "roughplastic",
                    "distribution": "beckmann",
                    "alpha": alpha,
                    "diffuse_reflectance": _rgb(_scale(kd, factor)),
                    "specular_reflectance": _rgb(_scale(ks, factor)),
                    "nonlinear": True,
                },
            )
        )
    elif not _is_black(kd):
        parts.append(
            (
                _max_component(kd),
                lambda factor: {"type": "diffuse", "reflectance": _rgb(_scale(kd, factor))},
            )
        )

    if not _is_black(km):

        def mirror(factor: float) -> dict[str, Any]:
            reflectance = _rgb(_scale(km, factor))
            if gloss > 0.0:
                return {
                    "type": "roughconductor",
                    "material": "none",
                    "distribution": "ggx",
                    "alpha": gloss_to_alpha(gloss),
                    "specular_reflectance": reflectance,
                }
            return {"type": "conductor", "material": "none", "specular_reflectance": reflectance}

        parts.append((_max_component(km), mirror))

    if not _is_black(kt):

        def dielectric(factor: float) -> dict[str, Any]:
            # glint: kt * (R * reflected + (1 - R) * refracted); Mitsuba uses exact Fresnel R.
            scaled = _rgb(_scale(kt, factor))
            bsdf = {
                "type": "roughdielectric" if gloss > 0.0 else "dielectric",
                "int_ior": ior,
                "ext_ior": 1.0,
                "specular_reflectance": scaled,
                "specular_transmittance": scaled,
            }
            if gloss > 0.0:
                bsdf["distribution"] = "ggx"
                bsdf["alpha"] = gloss_to_alpha(gloss)
            return bsdf

        parts.append((_max_component(kt), dielectric))

    if not parts:
        # Black: absorbs everything (glint would shade it ka * ambient only).
        return {"type": "twosided", "bsdf": _black_bsdf()}

    total_weight = sum(weight for weight, _ in parts)
    if len(parts) == 1:
        combined = parts[0][1](1.0)
    else:
        if total_weight > 1.0 + 1e-6:
            warnings.append(
                f"{where}: coefficients add up to more than 1; glint allows it, Mitsuba's "
                "blend then gains energy (fine for `direct`, not for `path`)"
            )
        # blendbsdf(w) = (1 - w) * bsdf_0 + w * bsdf_1. Folding the parts with weights
        # w_i / (running total) gives sum_i (w_i / W) * part_i; building part_i with its
        # coefficients times W / w_i makes that exactly sum_i coefficient_i * part_i,
        # since every part is linear in its coefficients.
        running_weight, combined = parts[0][0], parts[0][1](total_weight / parts[0][0])
        for weight, build in parts[1:]:
            running_weight += weight
            combined = {
                "type": "blendbsdf",
                "weight": weight / running_weight,
                "bsdf_0": combined,
                "bsdf_1": build(total_weight / weight),
            }

    if not _is_black(kt):
        return combined
    # Mitsuba's opaque BSDFs are black from behind; glint lights surfaces from both sides.
    return {"type": "twosided", "bsdf": combined}


def _black_bsdf() -> dict[str, Any]:
    return {"type": "diffuse", "reflectance": _rgb([0, 0, 0])}


def light_shapes(
    index: int, light: dict[str, Any], emitter_scale: float, warnings: list[str]
) -> tuple[dict[str, Any], int]:
    """The Mitsuba emitter (or emitting shape) for one glint light, and its shadow-ray count."""
    where = f"lights[{index}]"
    kind = light.get("type")
    samples = int(light.get("samples", 1))
    if kind in ("rect", "disk", "sphere"):
        radiance = _scale(
            _vec3(light.get("radiance", [1, 1, 1]), f"{where}.radiance"), emitter_scale
        )
        emitter = {"type": "area", "radiance": _rgb(radiance)}
        if kind == "rect":
            shape = {
                "type": "rectangle",
                "to_world": parallelogram_to_world(
                    _vec3(light["corner"], f"{where}.corner"),
                    _vec3(light["edge1"], f"{where}.edge1"),
                    _vec3(light["edge2"], f"{where}.edge2"),
                    where,
                ),
            }
        elif kind == "disk":
            shape = {
                "type": "disk",
                "to_world": disk_to_world(
                    _vec3(light["center"], f"{where}.center"),
                    _vec3(light["normal"], f"{where}.normal"),
                    float(light["radius"]),
                    where,
                ),
            }
        else:
            shape = {
                "type": "sphere",
                "center": _vec3(light["center"], f"{where}.center"),
                "radius": float(light["radius"]),
            }
        # The emitting surface itself reflects nothing (glint's lights are pure emitters).
        shape["bsdf"] = _black_bsdf()
        shape["emitter"] = emitter
        return shape, samples
    if kind == "point":
        color = _vec3(light.get("color", [1, 1, 1]), f"{where}.color")
        intensity = float(light.get("intensity", 1.0)) * emitter_scale
        return {
            "type": "point",
            "position": _vec3(light["position"], f"{where}.position"),
            "intensity": _rgb(_scale(color, intensity)),
        }, 1
    if kind == "directional":
        color = _vec3(light.get("color", [1, 1, 1]), f"{where}.color")
        intensity = float(light.get("intensity", 1.0)) * emitter_scale
        return {
            "type": "directional",
            "direction": _normalize(_vec3(light["direction"], f"{where}.direction"), where),
            "irradiance": _rgb(_scale(color, intensity)),
        }, 1
    raise SceneConversionError(f"{where}.type: unsupported light type {kind!r}")


def _mesh_file_has_normals(path: Path) -> bool:
    """Whether an OBJ or (ASCII header of a) PLY file carries per-vertex normals."""
    if path.suffix.lower() == ".obj":
        with open(path, errors="replace") as handle:
            return any(line.startswith("vn ") for line in handle)
    with open(path, "rb") as handle:
        for raw in handle:
            line = raw.decode("ascii", errors="replace").strip()
            if line.startswith("property") and line.split()[-1] == "nx":
                return True
            if line == "end_header":
                break
    return False


def object_shape(
    index: int,
    obj: dict[str, Any],
    bsdfs: dict[str, dict[str, Any]],
    scene_dir: Path,
    temp_dir: tempfile.TemporaryDirectory,
    warnings: list[str],
) -> dict[str, Any]:
    """The Mitsuba shape for one glint [[objects]] entry."""
    where = f"objects[{index}]"
    kind = obj.get("type")
    material = obj.get("material")
    if material not in bsdfs:
        raise SceneConversionError(f"{where}.material: unknown material {material!r}")
    if "velocity" in obj:
        warnings.append(
            f"{where}.velocity: motion blur is not translated (Mitsuba shape is static)"
        )
    bsdf = {"type": "ref", "id": f"mat_{material}"}

    if kind == "quad":
        shape = {
            "type": "rectangle",
            "to_world": parallelogram_to_world(
                _vec3(obj["corner"], f"{where}.corner"),
                _vec3(obj["edge1"], f"{where}.edge1"),
                _vec3(obj["edge2"], f"{where}.edge2"),
                where,
            ),
        }
    elif kind == "sphere":
        radius = float(obj["radius"])
        if radius <= 0.0:
            raise SceneConversionError(f"{where}.radius: must be positive")
        shape = {
            "type": "sphere",
            "center": _vec3(obj["center"], f"{where}.center"),
            "radius": radius,
        }
    elif kind == "box":
        shape = {
            "type": "cube",
            "to_world": box_to_world(
                _vec3(obj["min"], f"{where}.min"), _vec3(obj["max"], f"{where}.max"), where
            ),
        }
    elif kind == "plane":
        point = _vec3(obj["point"], f"{where}.point")
        normal = _normalize(_vec3(obj["normal"], f"{where}.normal"), where)
        tangent, bitangent = _orthonormal_basis(normal)
        shape = {
            "type": "rectangle",
            "to_world": _matrix_transform(
                [_scale(tangent, PLANE_HALF_SIZE), _scale(bitangent, PLANE_HALF_SIZE), normal],
                point,
            ),
        }
        warnings.append(
            f"{where}: infinite plane approximated by a square {2 * PLANE_HALF_SIZE:g} across"
        )
    elif kind == "triangle":
        vertices = obj["vertices"]
        if not (isinstance(vertices, list) and len(vertices) == 3):
            raise SceneConversionError(f"{where}.vertices: expected 3 points")
        points = [_vec3(v, f"{where}.vertices[{i}]") for i, v in enumerate(vertices)]
        if _length(_cross(_sub(points[1], points[0]), _sub(points[2], points[0]))) == 0.0:
            raise SceneConversionError(f"{where}.vertices: degenerate triangle")
        obj_path = Path(temp_dir.name) / f"triangle_{index}.obj"
        with open(obj_path, "w") as handle:
            handle.writelines(f"v {p[0]!r} {p[1]!r} {p[2]!r}\n" for p in points)
            handle.write("f 1 2 3\n")
        shape = {"type": "obj", "filename": str(obj_path), "face_normals": True}
    elif kind == "mesh":
        path = (scene_dir / obj["file"]).resolve()
        if not path.exists():
            raise SceneConversionError(f"{where}.file: {path} does not exist")
        if path.name.lower().endswith(".ply.gz"):
            unpacked = Path(temp_dir.name) / f"mesh_{index}.ply"
            with gzip.open(path, "rb") as source, open(unpacked, "wb") as target:
                shutil.copyfileobj(source, target)
            path = unpacked
        suffix = path.suffix.lower()
        if suffix not in (".obj", ".ply"):
            raise SceneConversionError(f"{where}.file: Mitsuba reads .obj and .ply, not {suffix}")
        # glint: file normals if present, computed ones with smooth = true, else face normals.
        # Mitsuba computes smooth normals unless face_normals is set, so decide here.
        smooth = bool(obj.get("smooth", False))
        shape = {
            "type": suffix[1:],
            "filename": str(path),
            "face_normals": not (smooth or _mesh_file_has_normals(path)),
        }
    elif kind in ("instance", "group"):
        raise SceneConversionError(
            f"{where}.type: {kind!r} is not translated yet (flatten the scene, or extend "
            "scripts/mitsuba_scene.py with Mitsuba's shapegroup / instance)"
        )
    else:
        raise SceneConversionError(f"{where}.type: unsupported object type {kind!r}")
    shape["bsdf"] = bsdf
    return shape


def sensor_dict(
    scene: dict[str, Any], width: int, height: int, spp: int, sampler: str, warnings: list[str]
) -> dict[str, Any]:
    """Perspective (or thin-lens) camera with film and sampler."""
    mi = _mitsuba()
    camera = scene.get("camera", {})
    position = _vec3(camera.get("position", [0, 0, 0]), "camera.position")
    look_at = _vec3(camera.get("look_at", [0, 0, -1]), "camera.look_at")
    up = _vec3(camera.get("up", [0, 1, 0]), "camera.up")
    fov = float(camera.get("fov", 40))
    settings = render_settings(scene)
    filter_name = settings["filter"]
    if filter_name not in FILTERS:
        raise SceneConversionError(f"render.filter: unknown filter {filter_name!r}")
    if filter_name != "box":
        warnings.append(
            f"render.filter = {filter_name!r}: Mitsuba's {FILTERS[filter_name]} filter uses its "
            "own default width, which may differ from glint's"
        )
    sensor: dict[str, Any] = {
        "type": "perspective",
        "fov": fov,
        "fov_axis": "y",
        "to_world": mi.ScalarTransform4f().look_at(origin=position, target=look_at, up=up),
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "pixel_format": "rgb",
            "component_format": "float32",
            "rfilter": {"type": FILTERS[filter_name]},
        },
        "sampler": {"type": sampler, "sample_count": spp},
    }
    aperture = float(camera.get("aperture", 0.0))
    if aperture > 0.0:
        sensor["type"] = "thinlens"
        sensor["aperture_radius"] = aperture / 2.0
        if "focus_distance" in camera:
            sensor["focus_distance"] = float(camera["focus_distance"])
        else:
            sensor["focus_distance"] = _length(_sub(look_at, position))
            warnings.append("camera.focus_distance: absent, taken as the distance to look_at")
    if "shutter" in camera:
        shutter = camera["shutter"]
        sensor["shutter_open"] = float(shutter[0])
        sensor["shutter_close"] = float(shutter[1])
    return sensor


_WHITTED_REGISTERED: set[str] = set()


def register_whitted_integrator() -> None:
    """Register `glint_whitted`, a Python integrator that traces glint's kind of paths.

    From each camera ray it follows one BSDF sample through every non-diffuse surface (mirror,
    glass - Fresnel chooses reflection or refraction - and rough metal), adding emission that
    the chain hits, for up to max_depth reflection/refraction rays like glint's `max_depth`.
    At the first diffuse surface it takes light samples (shadow rays, no MIS) and stops: no
    diffuse interreflection, as in glint with ambient 0. Like glint, it takes `emitter_samples`
    (the light's `samples`) where the camera ray itself lands on the diffuse surface, and
    `deeper_emitter_samples` (glint: one) at the end of a mirror or glass chain.

    This is the closest equal-work match to glint, but is Python code compiled by Dr.Jit:
    it runs fast in the llvm_ad_rgb variant; in scalar_rgb it would call Python for every
    sample, so it is refused there. It follows one branch at glass, as glint does with
    `fresnel = "choose"`; glint's default (`"split"`) traces both, reflection and refraction
    weighted by Schlick's R, which in the Cornell box is five times the secondary rays.
    """
    # @dr.syntax recompiles `sample` against the module's globals, not this function's
    # locals, so the two modules must be module-level names.
    global dr, mi
    import drjit as dr
    import mitsuba as mi

    variant = mi.variant()
    if variant in _WHITTED_REGISTERED:
        return
    if not variant.startswith(("llvm", "cuda")):
        raise SceneConversionError(
            "integrator whitted is a Python integrator: use a JIT variant such as llvm_ad_rgb"
        )

    class GlintWhittedIntegrator(mi.SamplingIntegrator):
        """Specular chains, then light sampling at the first diffuse vertex."""

        def __init__(self, props):
            super().__init__(props)
            self.max_depth = props.get("max_depth", 8)
            self.emitter_samples = props.get("emitter_samples", 1)
            self.deeper_emitter_samples = props.get("deeper_emitter_samples", 1)

        @dr.syntax
        def sample(self, scene, sampler, ray, medium=None, active=True):
            bsdf_context = mi.BSDFContext()
            ray = mi.Ray3f(ray)
            throughput = mi.Spectrum(1.0)
            radiance = mi.Spectrum(0.0)
            depth = mi.UInt32(0)
            active = mi.Bool(active)
            valid = mi.Bool(False)
            while dr.hint(active, max_iterations=self.max_depth + 1, label="glint_whitted"):
                si = scene.ray_intersect(ray, active)
                valid |= active & si.is_valid()
                # Emission seen by the camera or at the end of a specular chain.
                radiance += throughput * si.emitter(scene).eval(si, active)
                active &= si.is_valid()
                bsdf = si.bsdf(ray)
                diffuse = mi.has_flag(bsdf.flags(), mi.BSDFFlags.Diffuse)
                shade = active & diffuse
                # glint's rule: every sample of the light at a camera hit, fewer at deeper hits
                first = depth == 0
                count = dr.select(first, self.emitter_samples, self.deeper_emitter_samples)
                weight = 1.0 / mi.Float(count)
                most = max(self.emitter_samples, self.deeper_emitter_samples)
                for index in range(most):
                    take = shade & (index < count)
                    light, light_value = scene.sample_emitter_direction(
                        si, sampler.next_2d(take), True, take
                    )
                    bsdf_value = bsdf.eval(bsdf_context, si, si.to_local(light.d), take)
                    radiance += dr.select(take, throughput * bsdf_value * light_value * weight, 0)
                follow = active & ~diffuse & (depth < self.max_depth)
                bsdf_sample, bsdf_weight = bsdf.sample(
                    bsdf_context, si, sampler.next_1d(follow), sampler.next_2d(follow), follow
                )
                throughput *= bsdf_weight
                ray = si.spawn_ray(si.to_world(bsdf_sample.wo))
                depth += 1
                active = follow & (dr.max(throughput) > 0)
            return radiance, valid, []

    mi.register_integrator("glint_whitted", lambda props: GlintWhittedIntegrator(props))
    _WHITTED_REGISTERED.add(variant)


def integrator_dict(
    name: str, glint_max_depth: int, emitter_samples: int, deeper_emitter_samples: int = 1
) -> dict[str, Any]:
    """Mitsuba integrator for the comparison.

    direct: one shading point per camera ray, `emitter_samples` light samples plus one BSDF
        sample there (combined by MIS). Mirror and glass show only what their single BSDF
        sample hits *if it is an emitter*: no specular chains to lit walls.
    path: a path tracer whose depth covers glint's specular chains: glint's max_depth
        reflection/refraction rays plus the final hit and its light connection gives Mitsuba
        max_depth = glint max_depth + 2. Russian roulette is disabled up to that depth.
        It also adds diffuse interreflection, which glint (ambient = 0) does not compute.
    whitted: glint's own kind of paths, see `register_whitted_integrator` (JIT variants only);
        `deeper_emitter_samples` light samples at the end of a specular chain (glint: one).
    """
    if name == "direct":
        return {"type": "direct", "emitter_samples": emitter_samples, "bsdf_samples": 1}
    if name == "path":
        depth = glint_max_depth + 2
        return {"type": "path", "max_depth": depth, "rr_depth": depth}
    if name == "whitted":
        register_whitted_integrator()
        return {
            "type": "glint_whitted",
            "max_depth": glint_max_depth,
            "emitter_samples": emitter_samples,
            "deeper_emitter_samples": deeper_emitter_samples,
        }
    raise SceneConversionError(f"unknown integrator {name!r}; choose one of {INTEGRATORS}")


def convert_scene(
    scene: dict[str, Any],
    scene_dir: str | os.PathLike = ".",
    *,
    integrator: str = "direct",
    sampler: str = "independent",
    width: int | None = None,
    height: int | None = None,
    spp: int | None = None,
    max_depth: int | None = None,
    emitter_scale: float = math.pi,
    emitter_samples: int | None = None,
    deeper_emitter_samples: int | None = None,
) -> Conversion:
    """Build the Mitsuba scene dict for a parsed glint scene; overrides mirror glint's flags.

    Call `mitsuba.set_variant` first: transforms are built for the active variant.
    """
    _mitsuba()
    settings = render_settings(scene)
    width = int(width if width is not None else settings["width"])
    height = int(height if height is not None else settings["height"])
    spp = int(spp if spp is not None else settings["spp"])
    max_depth = int(max_depth if max_depth is not None else settings["max_depth"])
    warnings: list[str] = []
    temp_dir = tempfile.TemporaryDirectory(prefix="glint-mitsuba-")

    ambient = _vec3(settings["ambient"], "render.ambient")
    if not _is_black(ambient):
        warnings.append("render.ambient: Mitsuba has no ambient term; it is left out")
    if int(settings.get("glossy_samples", 1)) != 1:
        warnings.append("render.glossy_samples: Mitsuba draws one BSDF sample per vertex")

    scene_dict: dict[str, Any] = {"type": "scene"}
    bsdfs: dict[str, dict[str, Any]] = {}
    for name, material in scene.get("materials", {}).items():
        bsdf = material_bsdf(name, material, warnings)
        bsdf["id"] = f"mat_{name}"
        bsdfs[name] = bsdf
        scene_dict[f"mat_{name}"] = bsdf

    light_samples = 0
    for index, light in enumerate(scene.get("lights", [])):
        shape, samples = light_shapes(index, light, emitter_scale, warnings)
        scene_dict[f"light_{index}"] = shape
        light_samples += samples

    background = _vec3(settings["background"], "render.background")
    if not _is_black(background):
        scene_dict["background"] = {"type": "constant", "radiance": _rgb(background)}
        warnings.append(
            "render.background: a Mitsuba constant emitter also illuminates the scene, "
            "glint's background only colours rays that escape"
        )
    if light_samples == 0 and _is_black(background):
        warnings.append("the scene has no lights: the Mitsuba image is black")

    for index, obj in enumerate(scene.get("objects", [])):
        scene_dict[f"object_{index}"] = object_shape(
            index, obj, bsdfs, Path(scene_dir), temp_dir, warnings
        )

    scene_dict["sensor"] = sensor_dict(scene, width, height, spp, sampler, warnings)
    # Mitsuba picks one light per emitter sample, so the sum of the lights' shadow-ray counts
    # gives each light as many samples per shading point as glint sends it (in expectation).
    if emitter_samples is None:
        emitter_samples = max(light_samples, 1)
    elif emitter_samples != light_samples:
        warnings.append(
            f"emitter_samples = {emitter_samples} overrides the scene's {light_samples} light "
            "samples per shading point: not equal work with glint"
        )
    # glint samples each light once at a hit past a mirror or glass chain
    if deeper_emitter_samples is None:
        deeper_emitter_samples = max(len(scene.get("lights", [])), 1)
    scene_dict["integrator"] = integrator_dict(
        integrator, max_depth, emitter_samples, deeper_emitter_samples
    )
    if integrator == "direct":
        warnings.append(
            "integrator direct: mirror and glass show only emitters seen through one BSDF "
            "sample (no specular chains); use --integrator path for reflections of lit walls"
        )
    return Conversion(
        scene_dict=scene_dict,
        width=width,
        height=height,
        spp=spp,
        integrator=integrator,
        emitter_samples=emitter_samples,
        warnings=warnings,
        temp_dir=temp_dir,
    )


def load_glint_scene(path: str | os.PathLike, **options: Any) -> Conversion:
    """Read a glint scene file and convert it (see `convert_scene` for the options)."""
    return convert_scene(read_glint_scene(path), Path(path).resolve().parent, **options)


def setup_llvm_library() -> None:
    """Point Dr.Jit at Debian's libLLVM 19 unless DRJIT_LIBLLVM_PATH is already set."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return
    for candidate in (
        "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
        "/usr/lib/llvm-19/lib/libLLVM-19.so",
        "/usr/lib/aarch64-linux-gnu/libLLVM-19.so",
    ):
        if os.path.exists(candidate):
            os.environ["DRJIT_LIBLLVM_PATH"] = candidate
            return


def main(argv: list[str] | None = None) -> int:
    """Render a glint scene once with Mitsuba 3 (for looking at the translation)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", help="glint scene (.toml)")
    parser.add_argument("-o", "--output", default=None, help="image to write (.png or .exr)")
    parser.add_argument("--variant", default="scalar_rgb", help="scalar_rgb or llvm_ad_rgb")
    parser.add_argument("--integrator", choices=INTEGRATORS, default="direct")
    parser.add_argument("--sampler", default="independent", help="independent, stratified, ...")
    parser.add_argument("--width", type=int)
    parser.add_argument("--height", type=int)
    parser.add_argument("--spp", type=int)
    parser.add_argument("--max-depth", type=int, help="glint's max_depth (path integrator)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--emitter-samples", type=int, help="override the light samples")
    parser.add_argument(
        "--deeper-emitter-samples", type=int,
        help="whitted: light samples at the end of a specular chain (default: one per light)",
    )  # fmt: skip
    parser.add_argument("--print-dict", action="store_true", help="print the dict, do not render")
    args = parser.parse_args(argv)

    if args.variant.startswith("llvm"):
        setup_llvm_library()
    import mitsuba as mi

    mi.set_variant(args.variant)
    try:
        conversion = load_glint_scene(
            args.scene,
            integrator=args.integrator,
            sampler=args.sampler,
            width=args.width,
            height=args.height,
            spp=args.spp,
            max_depth=args.max_depth,
            emitter_samples=args.emitter_samples,
            deeper_emitter_samples=args.deeper_emitter_samples,
        )
    except (SceneConversionError, KeyError, OSError, tomllib.TOMLDecodeError) as error:
        print(f"error: {args.scene}: {error}", file=sys.stderr)
        return 2
    for warning in conversion.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if args.print_dict:
        import pprint

        pprint.pprint(conversion.scene_dict, width=110)
        return 0
    start = time.perf_counter()
    mitsuba_scene = mi.load_dict(conversion.scene_dict)
    loaded = time.perf_counter()
    image = mi.render(mitsuba_scene, spp=conversion.spp, seed=args.seed)
    import drjit as dr

    dr.eval(image)
    dr.sync_thread()
    rendered = time.perf_counter()
    output = args.output or f"{Path(args.scene).stem}-mitsuba-{args.variant}.png"
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    mi.util.write_bitmap(output, image, write_async=False)
    print(
        f"{output}: {conversion.width}x{conversion.height}, {conversion.spp} spp, "
        f"{conversion.integrator}; load {loaded - start:.3f} s, render {rendered - loaded:.3f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
