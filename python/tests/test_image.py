"""Images: PNG/EXR in and out, display in Jupyter."""

import io
import zlib

import numpy as np
import pytest

import parvo
from conftest import srgb8


def png_pixels(data):
    """Decodes an 8-bit, non-interlaced PNG with filter 0..4 (independent of parvo)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            hdr = body
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h = int.from_bytes(hdr[0:4], "big"), int.from_bytes(hdr[4:8], "big")
    depth, ctype = hdr[8], hdr[9]
    assert depth == 8
    c = {0: 1, 4: 2, 2: 3, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * c
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)], np.uint8).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        for i in range(stride):
            a = cur[i - c] if i >= c else 0
            b = prev[i]
            cc = prev[i - c] if i >= c else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - cc), abs(a - cc), abs(a + b - 2 * cc)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else cc)
            cur[i] = (line[i] + p) & 255
        out[y] = cur
        prev = cur
    return out.reshape(h, w, c).astype(np.uint8)


def test_repr_png_of_float_images_is_srgb8():
    a = np.linspace(0, 1, 5 * 4 * 3, dtype=np.float32).reshape(5, 4, 3)
    png = parvo.Image(a)._repr_png_()
    np.testing.assert_array_equal(png_pixels(png), srgb8(a))


def test_repr_png_of_uint8_images_is_the_bytes():
    a = (np.arange(3 * 7 * 4) * 7 % 256).astype(np.uint8).reshape(3, 7, 4)
    np.testing.assert_array_equal(png_pixels(parvo.Image(a)._repr_png_()), a)
    g = np.arange(12, dtype=np.uint8).reshape(3, 4)
    np.testing.assert_array_equal(png_pixels(parvo.Image(g)._repr_png_())[..., 0], g)
    t = parvo.Texture.from_array(a)
    np.testing.assert_array_equal(png_pixels(t._repr_png_()), a)
    img = parvo.Image(a)
    assert np.asarray(img) is a and img.shape == (3, 7, 4)


def test_save_and_read_round_trip(tmp_path):
    a = (np.arange(6 * 5 * 3) % 256).astype(np.uint8).reshape(6, 5, 3)
    parvo.save_image(a, tmp_path / "a.png")
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "a.png"), a)
    f = np.linspace(0, 2, 6 * 5 * 3, dtype=np.float32).reshape(6, 5, 3)
    parvo.save_image(f, tmp_path / "f.exr")
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "f.exr"), f)
    parvo.save_image(f, tmp_path / "f.png")  # linear float -> exact sRGB8 codes
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "f.png"), srgb8(f))
    parvo.Image(a).save(tmp_path / "b.png")
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "b.png"), a)


def test_save_errors(tmp_path):
    with pytest.raises(OSError, match="no_such_dir"):
        parvo.save_image(np.zeros((2, 2, 3), np.uint8), tmp_path / "no_such_dir" / "x.png")
    with pytest.raises(ValueError, match="unsupported"):
        parvo.save_image(np.zeros((2, 2, 3), np.uint8), tmp_path / "x.bmp")
    with pytest.raises(ValueError, match="dtype bool"):
        parvo.save_image(np.zeros((2, 2), bool), tmp_path / "x.png")


def test_rendered_image_displays():
    img = parvo.render(
        parvo.Scene.from_toml("[image]\nwidth = 4\nheight = 2\nbackground = [0.5, 0.5, 0.5]\n")
    )
    np.testing.assert_array_equal(png_pixels(parvo.Image(img)._repr_png_()), np.full((2, 4, 3), 188))
