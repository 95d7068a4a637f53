"""NumPy, Pillow and notebooks: to_srgb8, to_pil, PIL images and
``__array__`` objects wherever arrays go, compare."""

import numpy as np
import pytest

import parvo
from conftest import SCENES

SPHERES = SCENES / "bench" / "phong_spheres.toml"
SHOWCASE = SCENES / "showcase.toml"  # sRGB-encoded 8-bit output


class ArrayLike:
    """An object that is not an ndarray but has ``__array__`` (as a tensor)."""

    def __init__(self, a):
        self._a = np.asarray(a)

    def __array__(self, dtype=None, copy=None):
        return self._a if dtype is None else self._a.astype(dtype)


def test_to_srgb8_is_the_renderers_encoder():
    s = parvo.Scene.load(SHOWCASE)
    linear = parvo.render(s, width=40, height=30, spp=1)
    np.testing.assert_array_equal(parvo.to_srgb8(linear), parvo.render(s, width=40, height=30, spp=1, srgb8=True))
    np.testing.assert_array_equal(parvo.to_srgb8(np.float32([0, 1, 2, -1, 0.5])), [0, 255, 255, 0, 188])
    rgba = np.float32([[[1, 1, 1, 0.5]]])
    np.testing.assert_array_equal(parvo.to_srgb8(rgba), [[[255, 255, 255, 128]]])
    u8 = np.zeros((2, 2, 3), np.uint8)
    assert parvo.to_srgb8(u8) is u8
    with pytest.raises(ValueError, match="codes, not linear"):
        parvo.to_srgb8(np.zeros(3, np.uint16))


def test_to_pil_saves_the_clis_bytes(tmp_path):
    PIL = pytest.importorskip("PIL.Image")
    linear = parvo.render(SHOWCASE, width=40, height=30, spp=1)
    im = parvo.to_pil(linear)
    assert im.mode == "RGB" and im.size == (40, 30)
    im.save(tmp_path / "pil.png")
    parvo.save_image(linear, tmp_path / "parvo.png")
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "pil.png"), parvo.read_image(tmp_path / "parvo.png"))
    assert parvo.Image(linear).to_pil().tobytes() == im.tobytes()
    assert parvo.to_pil(np.zeros((4, 4), np.uint16)).mode.startswith("I")
    assert parvo.to_pil(np.zeros((4, 4, 4), np.float32)).mode == "RGBA"


def test_pil_images_and_array_likes_go_where_arrays_go(tmp_path):
    PIL = pytest.importorskip("PIL.Image")
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (8, 12, 3), dtype=np.uint8)
    want = parvo.Texture.from_array(a).levels()
    for source in (PIL.fromarray(a), ArrayLike(a)):
        got = parvo.Texture.from_array(source).levels()
        for x, y in zip(got, want):
            np.testing.assert_array_equal(x, y)
    grey = PIL.fromarray(a[..., 0])
    assert parvo.Texture.from_array(grey).shape == (8, 12, 1)
    assert parvo.Texture.from_array(PIL.fromarray(a).convert("RGBA")).channels == 4
    assert parvo.Texture.from_array(PIL.fromarray(a).convert("P")).channels == 3

    def scene(source):
        s = parvo.Scene(16, 12)
        s.set_camera(eye=[0, 3, 0.01], target=[0, 0, 0])
        s.add_texture("t", source)
        s.add_material("m", diffuse=[1, 1, 1], layers=[parvo.layer("t")])
        s.add_plane("m", size=[2, 2])
        s.add_directional_light([0, 1, 0])
        return parvo.render(s)

    base = scene(a)
    np.testing.assert_array_equal(scene(PIL.fromarray(a)), base)
    np.testing.assert_array_equal(scene(ArrayLike(a)), base)
    parvo.save_image(ArrayLike(a), tmp_path / "a.png")
    parvo.save_image(PIL.fromarray(a), tmp_path / "b.png")
    np.testing.assert_array_equal(parvo.read_image(tmp_path / "a.png"), parvo.read_image(tmp_path / "b.png"))
    m = parvo.Mesh(ArrayLike([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), ArrayLike([0, 1, 2]))
    assert m.triangle_count == 1


def test_compare_gives_the_clis_metrics_and_a_side_by_side_image():
    s = parvo.Scene.load(SPHERES)
    a = parvo.render(s, width=64, height=48, filter="nearest")
    b = parvo.render(s, width=64, height=48, filter="ewa")
    same = parvo.compare(a, a)
    assert same.psnr == float("inf") and same.ssim == pytest.approx(1.0) and same.max_error == 0
    cmp = parvo.compare(a, b, labels=("nearest", "ewa"))
    assert 10 < cmp.psnr < 100 and 0 < cmp.ssim < 1 and cmp.differing > 0
    assert cmp.image.shape == (48, 3 * 64 + 2 * 4, 3) and cmp.image.array.dtype == np.uint8
    assert cmp._repr_png_().startswith(b"\x89PNG")
    assert "nearest vs ewa" in repr(cmp)
    np.testing.assert_array_equal(cmp.image.array[:, :64], parvo.to_srgb8(a))
    with pytest.raises(ValueError, match="sizes differ"):
        parvo.compare(a, b[:10])
