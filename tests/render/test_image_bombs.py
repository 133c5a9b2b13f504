"""Images are decoded within one pixel budget, checked from the header before decoding (a small
file that decodes to gigabytes is refused with one line naming it), and an asset image must be
the size its record states."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from crafted_images import png
from hang_guard import raised_within
from sinewy.core.assets import MAX_IMAGE_PIXELS, Asset, ImageData, MaterialData, Nodes
from sinewy.render.assets import LoadedAsset
from sinewy.render.material import Texture, TextureError

SIDE = 8192  # SIDE x (SIDE + 1) is just over the budget


def test_the_budget_is_what_the_test_assumes() -> None:
    assert SIDE * SIDE == MAX_IMAGE_PIXELS


@pytest.mark.parametrize("width, height", [(SIDE, SIDE + 1), (100_000, 100_000),
                                           (2**31 - 1, 2**31 - 1)])
def test_a_bomb_is_refused_from_its_header(tmp_path: Path, width: int, height: int) -> None:
    path = tmp_path / "bomb.png"
    path.write_bytes(png(width, height, rows=height if width <= SIDE else 0))
    tracemalloc.start()
    try:
        with pytest.raises(TextureError) as error:
            Texture.from_file(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(error.value)  # ours, or Pillow's own check (past ours) for the hugest
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert f"more than the {MAX_IMAGE_PIXELS} pixels an image may have" in message
    assert peak < 32 << 20  # refused before decoding (a decode would take hundreds of MB)
    with pytest.raises(TextureError, match="more than"):
        Texture.from_encoded(path.read_bytes(), name="in memory")


def test_an_image_within_the_budget_decodes(tmp_path: Path) -> None:
    path = tmp_path / "ok.png"
    path.write_bytes(png(64, 32, colour=77))
    texture = Texture.from_file(path)
    assert texture.size == (64, 32)
    np.testing.assert_array_equal(texture.pixels[5, 7], [77, 77, 77, 255])


def test_an_asset_image_must_be_the_size_its_record_says() -> None:
    data = png(16, 8)
    assert Texture.from_encoded(data, name="ok", expected=(16, 8)).size == (16, 8)
    with pytest.raises(TextureError, match=r"^rec: the image is 16x8 pixels, its record says "
                                           r"4x4$"):
        Texture.from_encoded(data, name="rec", expected=(4, 4))


def test_a_fifo_is_not_opened(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.png")
    error = raised_within(lambda: Texture.from_file(tmp_path / "pipe.png"))
    assert isinstance(error, TextureError) and str(tmp_path / "pipe.png") in str(error)


@pytest.mark.parametrize("data, record, message", [
    (png(100_000, 100_000, rows=0), (16, 16), "pixels an image may have"),
    (png(SIDE, SIDE + 1), (SIDE, SIDE + 1), "pixels an image may have"),
    (png(16, 8), (8, 16), "its record says 8x16"),
])
def test_an_asset_image_bomb_is_a_warning_and_the_base_colour(data: bytes, record, message):
    """What ``spawn_asset`` and ``sinewy view`` draw with: the asset's material, whose image is
    decoded once; a bad one leaves the base colour, with a warning naming the file and image."""
    image = ImageData("bomb.png", np.frombuffer(data, np.uint8), *record)
    material = MaterialData("paint", np.ones(4, np.float32), np.zeros(3, np.float32), 0.0, 1.0,
                            base_color_texture=0)
    nodes = Nodes(["root"], np.array([-1], np.int32), np.array([[0, 1]], np.int32),
                  np.zeros((1, 3), np.float32), np.array([[0, 0, 0, 1]], np.float32),
                  np.ones((1, 3), np.float32), np.zeros(1, bool))
    asset = Asset(nodes, materials=[material], images=[image])
    loaded = LoadedAsset(Path("pack.snw"), asset, [])
    with pytest.warns(UserWarning) as caught:
        (made,) = loaded.materials()
    assert made.base_color_texture is None
    (warning,) = caught
    assert str(warning.message).startswith("pack.snw: image 0 'bomb.png': ")
    assert message in str(warning.message)


def test_a_snw_whose_image_is_a_bomb_loads_and_shows_its_base_colour(tmp_path: Path) -> None:
    """The 2.8 KB .snw that crashed ``spawn_asset`` and ``sinewy view``: a small PNG whose
    header says 100000 x 100000, in a record that says 16 x 16, loaded through the asset
    server as they load it."""
    from dataclasses import replace

    from sinewy.core.assets import write_asset
    from sinewy.core.assets.synthetic import synthetic_asset
    from sinewy.render.assets import AssetServer

    bomb = png(100_000, 100_000, rows=0)
    asset = synthetic_asset(vertices=50, bones=2, keys=20, clips=1)
    material = MaterialData("paint", np.array([0.2, 0.4, 0.6, 1.0], np.float32),
                            np.zeros(3, np.float32), 0.0, 1.0, base_color_texture=0)
    path = tmp_path / "bomb.snw"
    write_asset(path, replace(asset, materials=[material],
                              images=[ImageData("bomb.png", np.frombuffer(bomb, np.uint8), 16,
                                                16)]))
    assert path.stat().st_size < 64_000
    loaded = AssetServer().load(path)
    with pytest.warns(UserWarning, match=r"bomb\.snw: image 0 'bomb\.png': .*pixels an image"):
        (made,) = loaded.materials()
    assert made.base_color_texture is None
    assert made.base_color[:3] == pytest.approx((0.2, 0.4, 0.6))
