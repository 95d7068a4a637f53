"""Interoperability of `parvo maketx` with OpenImageIO (the `openimageio`
package from PyPI): OIIO reads our files as tiled, mip-mapped textures, and
parvo reads and renders a texture written by OIIO's make_texture."""

import math
import subprocess

import numpy as np
import pytest

from conftest import png_bytes, srgb_decode

oiio = pytest.importorskip("OpenImageIO", reason="the openimageio package is not installed (pip install openimageio)")


def run(*args):
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def texture_rgb8(w, h):
    """A smooth 8-bit sRGB colour image with checks, (h, w, 3)."""
    y, x = np.mgrid[0:h, 0:w]
    checks = ((x // 8 + y // 8) % 2).astype(np.float64)
    rgb = np.stack(
        [0.5 + 0.4 * np.sin(6.283 * x / w), 0.2 + 0.6 * y / h, 0.3 + 0.5 * checks * (1 - x / w)], axis=-1
    )
    return np.floor(rgb * 255 + 0.5).astype(np.uint8)


def mip_levels(path):
    """The (width, height) of every MIP level OIIO finds in subimage 0, and the tile size."""
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    try:
        spec = inp.spec()
        tile = (spec.tile_width, spec.tile_height)
        sizes = []
        while inp.seek_subimage(0, len(sizes)):
            s = inp.spec()
            sizes.append((s.width, s.height))
        return sizes, tile, spec
    finally:
        inp.close()


def test_oiio_reads_maketx_output_as_tiled_and_mip_mapped(tmp_path, cli):
    w, h = 300, 70
    rgb = texture_rgb8(w, h)
    (tmp_path / "in.png").write_bytes(png_bytes(rgb))
    out = tmp_path / "in.exr"
    run(cli, "maketx", tmp_path / "in.png", "-o", out, "--tile", "32")
    sizes, tile, spec = mip_levels(out)
    assert tile == (32, 32)
    expected = [(max(1, w >> d), max(1, h >> d)) for d in range(int(math.log2(max(w, h))) + 1)]
    assert sizes == expected
    assert len(sizes) == 9
    assert spec.get_string_attribute("wrapmodes") == "periodic,periodic"
    assert spec.get_string_attribute("textureformat") == "Plain Texture"
    # Level 0 holds the PNG decoded to linear, rounded to half.
    pixels = oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT)
    assert pixels.shape == (h, w, 3)
    want = srgb_decode(rgb / 255.0)
    np.testing.assert_allclose(pixels, want, rtol=2.0**-11, atol=2.0**-25)


def psnr8(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * math.log10(255.0**2 / mse)


SCENE = """
[camera]
eye = [0.0, 1.0, 0.0]
target = [0.0, 0.8263518223330697, -0.984807753012208]
up = [0.0, 1.0, 0.0]
fov_y = 60.0

[image]
width = 240
height = 135

[textures.t]
file = "{file}"
color_space = "linear"
filter = "{filter}"

[materials.m]
unlit = true
layers = [{{ texture = "t", mode = "replace" }}]

[[objects]]
material = "m"
plane = {{ size = [200.0, 200.0], uv_repeat = [40.0, 40.0] }}
"""


def test_parvo_reads_and_renders_an_oiio_make_texture_file(tmp_path, cli):
    # A linear float image, written flat by OIIO, made a texture by OIIO.
    n = 64
    linear = srgb_decode(texture_rgb8(n, n) / 255.0).astype(np.float32)
    src = tmp_path / "src.exr"
    buf = oiio.ImageBuf(oiio.ImageSpec(n, n, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, n, 0, n, 0, 1, 0, 3), linear)
    assert buf.write(str(src)), buf.geterror()
    tx = tmp_path / "oiio_tx.exr"
    config = oiio.ImageSpec()
    config.attribute("maketx:filtername", "box")
    ok = oiio.ImageBufAlgo.make_texture(oiio.MakeTxTexture, str(src), str(tx), config)
    assert ok, oiio.geterror()
    sizes, tile, _ = mip_levels(tx)
    assert tile[0] > 0 and len(sizes) == 7

    info = run(cli, "info", tx)
    assert "stored:       mip-mapped, sizes rounded down (the stored levels are used)" in info
    assert "stored levels: 7" in info

    # Rendered from OIIO's texture and from the flat source (parvo builds the
    # same 2x2 box pyramid): the same picture.
    for filt in ("trilinear", "ewa"):
        images = []
        for name in ("src.exr", "oiio_tx.exr"):
            scene = tmp_path / f"{name}.{filt}.toml"
            scene.write_text(SCENE.format(file=name, filter=filt))
            png = tmp_path / f"{name}.{filt}.png"
            run(cli, "render", scene, "-o", png)
            images.append(oiio.ImageBuf(str(png)).get_pixels(oiio.UINT8))
        a, b = images
        assert a.max() > 0
        assert psnr8(a, b) >= 50.0, (filt, psnr8(a, b))
