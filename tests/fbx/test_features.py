"""Converter features of format 3: materials and base colour textures (beside the FBX or
embedded), blend shapes and their weight tracks, curves extrapolated past their keys (crafted
FBX ASCII files), Maya skins moved after binding, the optional corner map and the file size."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import pytest
from fbx_ascii import HEADER, KTIME
from PIL import Image
from sinewy.anim.cli import pose_asset
from sinewy.anim.sampling import ClipSampler, Pose
from sinewy.core.assets import Asset, load_asset
from sinewy.fbx.cli import main
from sinewy.fbx.convert import convert_file

TEXTURES = "ufbx/blender_293_textures_7400_binary.fbx"
EMBEDDED = "ufbx/blender_293_embedded_textures_7400_binary.fbx"
DIFFUSE = "checkerboard_diffuse.png"


def _convert(src: Path, out: Path, **options) -> tuple[Asset, dict]:
    report = convert_file(src, out, **options)
    return load_asset(out), report


# ---------------------------------------------------------------- materials and textures


@pytest.mark.parametrize("name", [TEXTURES, EMBEDDED])
def test_base_colour_texture_is_stored(fbx_dir: Path, tmp_path: Path, name: str) -> None:
    asset, report = _convert(fbx_dir / name, tmp_path / "t.snw")
    assert report["warnings"] == []
    (material,) = asset.materials
    assert material.name == "Material.001"
    np.testing.assert_allclose(material.base_color, [0.8, 0.8, 0.8, 1.0], atol=1e-6)
    np.testing.assert_array_equal(material.emissive, [0, 0, 0])
    assert (material.metallic, material.roughness) == (0.0, 0.5)
    assert material.base_color_texture == 0
    (image,) = asset.images  # only the base colour texture, of the file's five
    expected = (fbx_dir / "ufbx" / "textures" / DIFFUSE).read_bytes()
    assert bytes(image.data) == expected  # the PNG as it is, embedded or beside the FBX
    assert (image.name, image.format) == (DIFFUSE, "png")
    with Image.open(io.BytesIO(expected)) as png:
        assert (image.width, image.height) == png.size
    assert asset.meshes[0].material_ids.tolist() == [0]
    assert asset.meshes[0].materials == ["Material.001"]


def _copy_textured(fbx_dir: Path, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy(fbx_dir / TEXTURES, folder))


def test_a_missing_texture_is_a_warning_naming_it(fbx_dir: Path, tmp_path: Path) -> None:
    asset, report = _convert(_copy_textured(fbx_dir, tmp_path / "alone"), tmp_path / "m.snw")
    (warning,) = report["warnings"]
    assert "'Material.001'" in warning and "textures\\\\checkerboard_diffuse.png" in warning
    assert "not found" in warning and "base colour" in warning
    assert f"'textures/{DIFFUSE}', '{DIFFUSE}'" in warning  # where it looked, relative
    assert str(tmp_path) not in warning  # no machine paths
    assert asset.images == [] and asset.materials[0].base_color_texture == -1
    np.testing.assert_allclose(asset.materials[0].base_color, [0.8, 0.8, 0.8, 1.0], atol=1e-6)
    assert asset.metadata["warnings"] == [warning]


@pytest.mark.parametrize("place", ["textures", "."])
def test_textures_are_found_by_relative_and_bare_name(fbx_dir: Path, tmp_path: Path,
                                                      place: str) -> None:
    """Beside the copy: in the relative folder the FBX names, or the bare file name."""
    fbx = _copy_textured(fbx_dir, tmp_path / "copy")
    (tmp_path / "copy" / place).mkdir(exist_ok=True)
    shutil.copy(fbx_dir / "ufbx" / "textures" / DIFFUSE, tmp_path / "copy" / place)
    asset, report = _convert(fbx, tmp_path / "f.snw")
    assert report["warnings"] == [] and len(asset.images) == 1


def test_an_unreadable_texture_falls_back_to_the_base_colour(fbx_dir: Path,
                                                             tmp_path: Path) -> None:
    fbx = _copy_textured(fbx_dir, tmp_path / "bad")
    (tmp_path / "bad" / "textures").mkdir()
    png = (fbx_dir / "ufbx" / "textures" / DIFFUSE).read_bytes()
    (tmp_path / "bad" / "textures" / DIFFUSE).write_bytes(png[:len(png) // 2])  # truncated
    asset, report = _convert(fbx, tmp_path / "b.snw")
    (warning,) = report["warnings"]
    assert "not a readable image" in warning and DIFFUSE in warning
    assert asset.images == [] and asset.materials[0].base_color_texture == -1


def test_other_image_formats_are_stored_as_png(fbx_dir: Path, tmp_path: Path) -> None:
    fbx = _copy_textured(fbx_dir, tmp_path / "bmp")
    (tmp_path / "bmp" / "textures").mkdir()
    with Image.open(fbx_dir / "ufbx" / "textures" / DIFFUSE) as png:
        pixels = np.asarray(png.convert("RGB"))
        png.convert("RGB").save(tmp_path / "bmp" / "textures" / DIFFUSE, format="BMP")
    asset, report = _convert(fbx, tmp_path / "p.snw")
    (image,) = asset.images
    assert report["warnings"] == [] and image.format == "png"
    with Image.open(io.BytesIO(bytes(image.data))) as stored:
        np.testing.assert_array_equal(np.asarray(stored.convert("RGB")), pixels)


# ---------------------------------------------------------------- blend shapes


BLEND = "ufbx/maya_blend_inbetween_7500_binary.fbx"


def test_blend_channels_and_in_between_shapes(features_dir: Path, tmp_path: Path) -> None:
    asset, report = _convert(features_dir / BLEND, tmp_path / "b.snw", max_error_mm=0.0)
    assert report["warnings"] == [] and report["blend_shapes"]["channels"] == 2
    targets = asset.meshes[0].morph_targets
    assert targets.channel_names == ["KeyBlend.LiftTop", "KeyBlend.MoveToSide"]
    np.testing.assert_allclose(targets.shape_weights, [0.5, 1.0, -0.499, -0.249, 1.0],
                               atol=1e-6)
    assert targets.channel_shapes.tolist() == [[0, 2], [2, 3]]
    np.testing.assert_allclose(targets.channel_weights, [-1.0, 2.0])  # the scene's own
    clip = asset.clips[0]
    assert clip.weight_channel.tolist() == [0, 1]
    frames = round(clip.duration * clip.sample_rate) + 1
    for track in range(2):  # lossless: every frame off a straight line is a key
        keys = slice(*clip.weight_key_offset[track:track + 2].tolist())
        assert clip.weight_key_frames[keys][[0, -1]].tolist() == [0, frames - 1]


def _every_frame(asset: Asset) -> list[np.ndarray]:
    clip = asset.clips[0]
    return [np.concatenate(pose_asset(asset, clip, f / clip.sample_rate))
            for f in range(round(clip.duration * clip.sample_rate) + 1)]


def test_weight_tracks_keep_vertices_within_the_bound(features_dir: Path,
                                                      tmp_path: Path) -> None:
    exact, _ = _convert(features_dir / BLEND, tmp_path / "exact.snw", max_error_mm=0.0)
    reduced, _ = _convert(features_dir / BLEND, tmp_path / "reduced.snw", max_error_mm=0.1)
    assert len(reduced.clips[0].weight_values) < len(exact.clips[0].weight_values)
    gap = max(float(np.linalg.norm(a - b, axis=1).max())
              for a, b in zip(_every_frame(exact), _every_frame(reduced), strict=True))
    assert gap * 1000 <= 0.1, gap * 1000


# ---------------------------------------------------------------- past the last key

MODES = {"C": "constant", "R": "cycle", "A": "cycle with offset", "M": "oscillate",
         "K": "linear"}


def crafted_fbx(pre: str, post: str, keys: list[tuple[int, float]], stop: int) -> str:
    """FBX 7.4 ASCII: one null whose X translation has linear keys (frame, value) at 24 fps
    and the given pre/post-infinity modes, in a stack of frames 0..stop (1 unit = 1 m)."""
    frame = KTIME // 24
    times = ",".join(str(f * frame) for f, _ in keys)
    values = ",".join(repr(v) for _, v in keys)
    return HEADER + f"""Objects:  {{
\tModel: 1000, "Model::mover", "Null" {{
\t\tVersion: 232
\t\tProperties70:  {{
\t\t\tP: "Lcl Translation", "Lcl Translation", "", "A",0,0,0
\t\t}}
\t}}
\tAnimationStack: 2000, "AnimStack::Take", "" {{
\t\tProperties70:  {{
\t\t\tP: "LocalStart", "KTime", "Time", "",0
\t\t\tP: "LocalStop", "KTime", "Time", "",{stop * frame}
\t\t}}
\t}}
\tAnimationLayer: 2001, "AnimLayer::Base", "" {{
\t}}
\tAnimationCurveNode: 2002, "AnimCurveNode::T", "" {{
\t\tProperties70:  {{
\t\t\tP: "d|X", "Number", "", "A",0
\t\t\tP: "d|Y", "Number", "", "A",0
\t\t\tP: "d|Z", "Number", "", "A",0
\t\t}}
\t}}
\tAnimationCurve: 2003, "AnimCurve::", "" {{
\t\tDefault: 0
\t\tKeyVer: 4009
\t\tKeyTime: *{len(keys)} {{
\t\t\ta: {times}
\t\t}}
\t\tKeyValueFloat: *{len(keys)} {{
\t\t\ta: {values}
\t\t}}
\t\tKeyAttrFlags: *1 {{
\t\t\ta: 260
\t\t}}
\t\tKeyAttrDataFloat: *4 {{
\t\t\ta: 0,0,0,0
\t\t}}
\t\tKeyAttrRefCount: *1 {{
\t\t\ta: {len(keys)}
\t\t}}
\t\tPre-Extrapolation:  {{
\t\t\tType: {pre}
\t\t\tRepetition: -1
\t\t}}
\t\tPost-Extrapolation:  {{
\t\t\tType: {post}
\t\t\tRepetition: -1
\t\t}}
\t}}
}}
Connections:  {{
\tC: "OO",1000,0
\tC: "OO",2001,2000
\tC: "OO",2002,2001
\tC: "OP",2002,1000, "Lcl Translation"
\tC: "OP",2003,2002, "d|X"
}}
"""


def curve(keys: list[tuple[int, float]], frame: float) -> float:
    """The linear curve through ``keys`` inside their range."""
    frames, values = zip(*keys, strict=True)
    return float(np.interp(frame, frames, values))


def extrapolated(mode: str, keys: list[tuple[int, float]], frame: float) -> float:
    """What the modes mean (FBX / Maya pre- and post-infinity), per frame, for linear keys."""
    first, last = keys[0][0], keys[-1][0]
    if first <= frame <= last:
        return curve(keys, frame)
    span, rise = last - first, keys[-1][1] - keys[0][1]
    after = frame > last
    if mode == "C":
        return keys[-1][1] if after else keys[0][1]
    if mode == "K":  # the end segment's slope
        (f0, v0), (f1, v1) = keys[-2:] if after else keys[:2]
        return v1 + (v1 - v0) / (f1 - f0) * (frame - f1) if after else \
            v0 + (v1 - v0) / (f1 - f0) * (frame - f0)
    if after:  # repeats of [first, last) after the keys
        cycles, inside = divmod(frame - first, span)
        ahead = first + inside
    else:  # repeats of (first, last] before them (ufbx's convention at the seams)
        cycles, back = divmod(first - frame, span)
        cycles, ahead = -cycles - 1, last - back
    if mode == "R":
        return curve(keys, ahead)
    if mode == "A":
        return curve(keys, ahead) + cycles * rise
    # "M": back and forth, one span each way
    return curve(keys, ahead if cycles % 2 == 0 else first + last - ahead)


@pytest.mark.parametrize("mode", list(MODES), ids=list(MODES.values()))
@pytest.mark.parametrize("side", ["post", "pre"])
def test_curves_go_on_past_their_keys_as_their_mode_says(tmp_path: Path, mode: str,
                                                         side: str) -> None:
    """Keys end at frame 10 (post) or start at 30 (pre) of a 0..40 stack; the baked clip,
    sampled by the runtime at every frame, follows the curve's extrapolation."""
    keys = [(0, 0.0), (5, 2.0), (10, 1.0)] if side == "post" else [(30, 0.0), (35, 2.0),
                                                                   (40, 1.0)]
    text = crafted_fbx("C" if side == "post" else mode, mode if side == "post" else "C",
                       keys, stop=40)
    (tmp_path / "crafted.fbx").write_text(text)
    asset, _ = _convert(tmp_path / "crafted.fbx", tmp_path / "c.snw", max_error_mm=0.0,
                        quantise=False)
    clip = asset.clips[0]
    node = asset.nodes.names.index("mover")
    sampler, pose = ClipSampler(clip, len(asset.nodes)), Pose.rest(asset.nodes)
    for frame in range(41):
        sampler.sample(frame / 24, pose)
        assert pose.translation[node, 0] == pytest.approx(
            extrapolated(mode, keys, frame), abs=1e-5), (frame, MODES[mode])


# ---------------------------------------------------------------- Maya skins moved after binding


def test_only_maya_skins_moved_after_binding_follow_their_node(fbx_dir: Path,
                                                               features_dir: Path,
                                                               tmp_path: Path) -> None:
    moved, _ = _convert(features_dir / "ufbx/maya_transformed_skin_7700_binary.fbx",
                        tmp_path / "moved.snw", corner_map=True)
    assert moved.meshes[0].skin_to_node is not None
    for name in ("ufbx/maya_kenney_character_7700_binary.fbx",  # Maya, not moved
                 "ufbx/blender_279_sausage_6100_ascii.fbx"):  # a Blender bind pose off by 1
        asset, _ = _convert(fbx_dir / name, tmp_path / "other.snw")
        assert all(m.skin_to_node is None for m in asset.meshes), name


def test_without_skin_to_node_the_moved_skin_misses_maya(features_dir: Path,
                                                         tmp_path: Path) -> None:
    """The correction is what makes the reference frames match (test_fidelity): without it
    the mesh is off by units."""
    from reference_frames import corner_errors, read_obj
    from sinewy.anim.cli import to_source_space

    asset, _ = _convert(features_dir / "ufbx/maya_transformed_skin_7700_binary.fbx",
                        tmp_path / "moved.snw", max_error_mm=0.0, corner_map=True)
    reference = read_obj(features_dir / "ufbx" / "maya_transformed_skin_4.obj")
    clip = asset.clips[0]
    with_it = corner_errors(asset, to_source_space(asset, pose_asset(asset, clip, 4 / 24)),
                            reference)
    asset.meshes[0].skin_to_node = None
    without = corner_errors(asset, to_source_space(asset, pose_asset(asset, clip, 4 / 24)),
                            reference)
    assert max(with_it.values()) <= reference.tolerance < 1.0 < max(without.values())


# ---------------------------------------------------------------- corner map and size


def test_the_corner_map_is_stored_with_the_flag(fbx_dir: Path, tmp_path: Path) -> None:
    src = fbx_dir / "ufbx/maya_cube_7100_binary.fbx"
    assert main(["convert", str(src), "-o", str(tmp_path / "plain.snw")]) == 0
    assert main(["convert", str(src), "-o", str(tmp_path / "map.snw"), "--corner-map"]) == 0
    plain, mapped = load_asset(tmp_path / "plain.snw"), load_asset(tmp_path / "map.snw")
    assert plain.meshes[0].corner_vertices is None
    assert len(mapped.meshes[0].corner_vertices) == 24
    assert mapped.metadata["options"]["corner_map"] is True
    assert "corner_map" not in plain.metadata["options"]
    assert plain.metadata["cache_key"] != mapped.metadata["cache_key"]


def test_a_mixamo_character_is_about_half_its_fbx(fbx_dir: Path, tmp_path: Path) -> None:
    """Idle.fbx (the character and 2 s of motion capture, 2.16 MB) was 2.31 MB as version 2;
    the 16-bit layout without the corner map makes it 1.35 MB. What is left is the GPU
    layout itself (positions float32, 16-bit indices, joints and weights)."""
    src = fbx_dir / "mixamo" / "Idle.fbx"
    if not src.is_file():
        pytest.skip(f"{src} not found")
    asset, report = _convert(src, tmp_path / "idle.snw")
    size = report["size"]
    assert size["snw"] <= 0.65 * size["source"], size
    vertices = sum(len(m.positions) for m in asset.meshes)
    per_vertex = 12 + 4 + 4 + 4 * (2 + 2)  # position, normal, uv; 4 joints and weights
    indices = sum(m.indices.nbytes for m in asset.meshes)
    assert vertices * per_vertex + indices <= size["snw"] <= vertices * per_vertex + indices \
        + 0.05 * size["source"]


def test_an_emissive_material_arrives_factored_and_srgb_encoded(fbx_dir: Path,
                                                               tmp_path: Path) -> None:
    """Every shared material has emissive 0, so dropping the emission factor or the sRGB
    encoding passed. A Maya lambert given an emissive colour (0.2, 0.5, 0.9) and factor 0.5:
    the asset holds the linear product, the render Material its sRGB encoding (IEC 61966-2-1,
    written out here; tests/render draws a Material's emissive)."""
    from sinewy.render.material import Material

    text = (fbx_dir / "ufbx" / "maya_pivots_7500_ascii.fbx").read_text()
    marker = 'P: "Emissive", "Vector3D", "Vector", "",0,0,0'
    assert text.count(marker) == 1
    text = text.replace(marker, 'P: "EmissiveColor", "Color", "", "A",0.2,0.5,0.9\n'
                                '\t\t\tP: "EmissiveFactor", "Number", "", "A",0.5\n\t\t\t' + marker)
    (tmp_path / "glow.fbx").write_text(text)
    asset, _ = _convert(tmp_path / "glow.fbx", tmp_path / "glow.snw")
    (material,) = asset.materials
    np.testing.assert_allclose(material.emissive, [0.1, 0.25, 0.45], atol=1e-6)
    encoded = Material.from_data(material).emissive
    by_hand = [1.055 * c ** (1 / 2.4) - 0.055 for c in (0.1, 0.25, 0.45)]  # all above 0.0031308
    np.testing.assert_allclose(encoded, by_hand, atol=1e-6)
    np.testing.assert_allclose(encoded, [0.349190, 0.537099, 0.701411], atol=1e-6)


def test_a_bind_pose_off_by_1_mm_or_a_tenth_of_a_degree_is_detected() -> None:
    """``skin_to_node`` is kept where the node's world matrix times geometry_to_node @
    inverse(bind) is not the identity (to 1e-5). A root node at (0.3, 1.2, -0.4), scale 1,
    its matrix written out by hand: the bind equal to it is no correction; moved by 1 mm, or
    turned by 0.1 deg about z, it is one (a tolerance widened to 1e-2 missed both)."""
    from types import SimpleNamespace

    from sinewy.fbx.adapter.extraction import _skin_to_node

    t = np.array([0.3, 1.2, -0.4])
    nodes = SimpleNamespace(translation=t[None], rotation=np.array([[0.0, 0.0, 0.0, 1.0]]),
                            scale=np.ones((1, 3)), parents=np.array([-1]),
                            levels=np.array([[0, 1]]))
    mesh = SimpleNamespace(geometry_to_node=np.eye(4, dtype=np.float32), node=0)
    bind = np.eye(4)
    bind[:3, 3] = t  # the node's world matrix at rest
    assert _skin_to_node(nodes, [], mesh, bind) is None
    moved = bind.copy()
    moved[0, 3] += 0.001
    angle = np.radians(0.1)
    turned = bind @ np.array([[np.cos(angle), -np.sin(angle), 0, 0],
                              [np.sin(angle), np.cos(angle), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    for off in (moved, turned):
        correction = _skin_to_node(nodes, [], mesh, off)
        assert correction is not None
        np.testing.assert_allclose(correction, np.linalg.inv(off), atol=1e-6)
    clip = SimpleNamespace(translation=(t + np.array([0, 0, 0.001]))[None],
                           rotation=nodes.rotation, scale=nodes.scale)  # moved in a frame only
    assert _skin_to_node(nodes, [clip], mesh, bind) is not None
