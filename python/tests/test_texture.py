"""Texture: arrays and files in, pyramids out, vectorised sampling."""

import numpy as np
import pytest

import parvo
from conftest import srgb8, srgb_decode


def ramp(h=4, w=4, c=3):
    """A float32 linear texture with distinct texels: value = (y * w + x) / 16 + k / 100."""
    y, x, k = np.meshgrid(np.arange(h), np.arange(w), np.arange(c), indexing="ij")
    return ((y * w + x) / 16.0 + k / 100.0).astype(np.float32)


def centres(n):
    return (np.arange(n) + 0.5) / n


def test_from_array_properties():
    t = parvo.Texture.from_array(np.zeros((6, 10, 4), np.uint8))
    assert (t.width, t.height, t.channels) == (10, 6, 4)
    assert t.shape == (6, 10, 4)
    assert t.dtype == np.uint8
    assert t.color_space == "srgb"  # integer samples default to sRGB, as files
    assert t.level_count == 4  # 10x6, 5x3, 2x1, 1x1
    assert parvo.Texture.from_array(np.zeros((2, 2), np.float64)).color_space == "linear"
    assert parvo.Texture.from_array(np.zeros((2, 2), np.float64)).dtype == np.float32
    g = parvo.Texture.from_array(np.zeros((3, 5), np.uint16), color_space="linear")
    assert (g.channels, g.dtype, g.color_space) == (1, np.uint16, "linear")
    np.testing.assert_array_equal(g.to_array(), np.zeros((3, 5, 1), np.uint16))


def test_nearest_at_texel_centres_gives_the_texels():
    a = ramp()
    t = parvo.Texture.from_array(a)
    v, u = np.meshgrid(centres(4), centres(4), indexing="ij")
    out = t.sample(u, v, filter="nearest")
    assert out.shape == (4, 4, 4)
    np.testing.assert_array_equal(out[..., :3], a)
    np.testing.assert_array_equal(out[..., 3], 1.0)


def test_bilinear_halfway_is_the_mean():
    a = ramp()
    t = parvo.Texture.from_array(a)
    # Halfway between texel (0, 0) and (1, 0) (u = 0.25), and the centre of four texels.
    out = t.sample([0.25, 0.25], [0.125, 0.25], filter="bilinear")
    np.testing.assert_allclose(out[0, :3], (a[0, 0] + a[0, 1]) / 2, rtol=0, atol=1e-6)
    np.testing.assert_allclose(out[1, :3], a[:2, :2].mean(axis=(0, 1)), rtol=0, atol=1e-6)


def test_wrap_modes():
    a = ramp()
    t = parvo.Texture.from_array(a)
    u0 = centres(4)[1]
    kw = dict(filter="nearest")
    np.testing.assert_array_equal(t.sample(u0 + 1, 0.125, **kw), t.sample(u0, 0.125, **kw))
    np.testing.assert_array_equal(
        t.sample(1.3, 0.125, wrap="clamp", **kw)[:3], a[0, 3]
    )
    np.testing.assert_array_equal(  # mirrored: u in (1, 2) reads the row backwards
        t.sample(1 + u0, 0.125, wrap="mirror", **kw)[:3], a[0, 2]
    )
    np.testing.assert_array_equal(
        t.sample(1.5, 0.125, wrap="border", border=(1, 0.5, 0, 1), **kw), [1, 0.5, 0, 1]
    )
    # Per axis: clamp u, repeat v.
    np.testing.assert_array_equal(
        t.sample(-0.5, 1 + 0.125, wrap_u="clamp", wrap_v="repeat", **kw)[:3], a[0, 0]
    )


def test_srgb_texels_are_decoded_to_linear():
    t = parvo.Texture.from_array(np.full((2, 2, 3), 128, np.uint8))
    out = t.sample(0.3, 0.6, filter="nearest")
    # 8-bit colour textures are filtered from a 16-bit linear copy in units
    # of 2^-15 (docs/filters.md): within 2^-16 of the exact decode.
    np.testing.assert_allclose(out[:3], srgb_decode(128 / 255), rtol=0, atol=2**-16)
    lin = parvo.Texture.from_array(np.full((2, 2, 3), 128, np.uint8), color_space="linear")
    np.testing.assert_allclose(lin.sample(0.3, 0.6)[:3], 128 / 255, rtol=0, atol=2**-16)


def test_alpha_is_premultiplied():
    t = parvo.Texture.from_array(np.float32([[[0.8, 0.4, 0.2, 0.5]]]))
    np.testing.assert_allclose(t.sample(0.5, 0.5), [0.4, 0.2, 0.1, 0.5], atol=1e-7)


@pytest.mark.parametrize("filter", parvo.FILTERS)
def test_a_constant_texture_samples_to_its_constant_at_any_footprint(filter):
    t = parvo.Texture.from_array(np.full((64, 32, 3), 0.375, np.float32))
    rng = np.random.default_rng(1)
    n = 500
    u, v = rng.uniform(-2, 3, n), rng.uniform(-2, 3, n)
    d = rng.uniform(-0.5, 0.5, (4, n)) * rng.choice([1e-4, 1e-2, 0.3], (4, n))
    out = t.sample(u, v, *d, filter=filter)
    np.testing.assert_allclose(out[:, :3], 0.375, rtol=0, atol=2e-6)
    np.testing.assert_allclose(out[:, 3], 1.0, rtol=0, atol=2e-6)


def test_trilinear_footprint_of_two_texels_reads_level_one():
    a = ramp(8, 8)
    t = parvo.Texture.from_array(a)
    level1 = a.reshape(4, 2, 4, 2, 3).mean(axis=(1, 3))
    v, u = np.meshgrid(centres(4), centres(4), indexing="ij")
    out = t.sample(u, v, 2 / 8, 0, 0, 2 / 8)
    np.testing.assert_allclose(out[..., :3], level1, rtol=0, atol=1e-6)


def test_sample_broadcasts_and_matches_single_lookups():
    t = parvo.Texture.from_array(ramp(16, 16))
    u = np.linspace(-0.3, 1.7, 6).reshape(2, 3)
    out = t.sample(u, 0.4, 0.05, 0.0, 0.0, 0.02, filter="ewa")
    assert out.shape == (2, 3, 4)
    assert out.dtype == np.float32
    for idx in np.ndindex(2, 3):
        one = t.sample(u[idx], 0.4, 0.05, 0.0, 0.0, 0.02, filter="ewa")
        np.testing.assert_array_equal(out[idx], one)
    assert t.sample(np.zeros(0), np.zeros(0)).shape == (0, 4)
    assert t.sample(0.5, 0.5).shape == (4,)
    # Longer than one batch of the native loop (1024), with per-sample footprints.
    big_u = np.linspace(0, 1, 3000)
    big = t.sample(big_u, big_u[::-1], big_u / 10, 0, 0, 0.01)
    np.testing.assert_array_equal(big[2500], t.sample(big_u[2500], big_u[499], big_u[2500] / 10, 0, 0, 0.01))


def test_box_mipmap_levels():
    a = ramp(8, 4)
    levels = parvo.Texture.from_array(a).mipmap()
    assert [l.shape for l in levels] == [(8, 4, 3), (4, 2, 3), (2, 1, 3), (1, 1, 3)]
    np.testing.assert_array_equal(levels[0], a)
    np.testing.assert_allclose(levels[1], a.reshape(4, 2, 2, 2, 3).mean(axis=(1, 3)), atol=1e-6)
    np.testing.assert_allclose(levels[3][0, 0], a.mean(axis=(0, 1)), atol=1e-6)


def test_srgb_mipmap_averages_in_linear_light():
    # Black and white texels: level 1 is linear 0.5, stored as sRGB code 188 (not 128).
    a = np.zeros((2, 2, 3), np.uint8)
    a[0, 0] = a[1, 1] = 255
    levels = parvo.Texture.from_array(a).mipmap("box")
    assert levels[1].dtype == np.uint8
    np.testing.assert_array_equal(levels[1][0, 0], srgb8(0.5))
    assert srgb8(0.5) == 188
    for kernel in ("kaiser", "lanczos"):
        ls = parvo.Texture.from_array(ramp(16, 16)).mipmap(kernel)
        assert len(ls) == 5
    t = parvo.Texture.from_array(ramp(16, 16))
    assert [x.shape for x in t.levels()] == [x.shape for x in t.mipmap()]


def test_open_reads_files(tmp_path):
    a = (np.arange(5 * 7 * 3) % 251).astype(np.uint8).reshape(5, 7, 3)
    p = tmp_path / "t.png"
    parvo.save_image(a, p)
    t = parvo.Texture.open(p)
    assert (t.shape, t.color_space) == ((5, 7, 3), "srgb")
    np.testing.assert_array_equal(t.to_array(), a)
    assert parvo.Texture.open(p, "linear").color_space == "linear"


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="dtype int64"):
        parvo.Texture.from_array(np.zeros((2, 2), np.int64))
    with pytest.raises(ValueError, match="1 to 4 channels"):
        parvo.Texture.from_array(np.zeros((2, 2, 5), np.uint8))
    with pytest.raises(ValueError, match=r"shape \(H, W\) or \(H, W, C\)"):
        parvo.Texture.from_array(np.zeros(4, np.uint8))
    with pytest.raises(ValueError, match="both sides must be at least 1"):
        parvo.Texture.from_array(np.zeros((0, 3, 3), np.uint8))
    with pytest.raises(ValueError, match="color_space `rgb`"):
        parvo.Texture.from_array(np.zeros((2, 2), np.uint8), "rgb")
    with pytest.raises(ValueError, match="kernel `gauss`"):
        parvo.Texture.from_array(np.zeros((2, 2), np.uint8), kernel="gauss")
    with pytest.raises(ValueError):
        parvo.Texture.from_array(np.zeros((4, 4, 4), np.uint8), alpha_coverage=2.0)
    t = parvo.Texture.from_array(np.zeros((2, 2), np.uint8))
    with pytest.raises(ValueError, match="filter `cubic`: expected one of nearest, bilinear"):
        t.sample(0.5, 0.5, filter="cubic")
    with pytest.raises(ValueError, match="wrap `tile`"):
        t.sample(0.5, 0.5, wrap="tile")
    with pytest.raises(ValueError):
        t.sample(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="level 5"):
        t.to_array(5)
    with pytest.raises(TypeError):
        parvo.Texture(None)


def test_huge_coordinates_do_not_crash_and_non_finite_ones_are_named():
    t = parvo.Texture.from_array(ramp(8, 8))
    vals = np.float32([1e30, -1e30, 0.5, 3e38])
    for f in parvo.FILTERS:
        out = t.sample(vals, vals[::-1], vals, 0, 0, vals, filter=f)
        assert out.shape == (4, 4)
    bad = np.float32([0.5, 0.5, np.nan, np.inf])
    with pytest.raises(ValueError, match=r"v\[2\] is NaN"):
        t.sample(0.5, bad)
    with pytest.raises(ValueError, match=r"dvdy\[3\] is inf"):
        t.sample(0.5, 0.5, dvdy=np.float32([0, 0, 0, np.inf]))


def test_open_errors(tmp_path):
    with pytest.raises(OSError, match="missing.png"):
        parvo.Texture.open(tmp_path / "missing.png")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(ValueError, match="junk.png: cannot decode"):
        parvo.Texture.open(junk)
