"""parvo.procedural: baking as `parvo texture` does."""

import subprocess

import numpy as np
import pytest

import parvo
from conftest import srgb8


def test_checker_texels_are_exact():
    # The default checker: 8 x 8 cells of linear 0.8 and 0.2; on 16 x 16
    # texels every texel lies inside one cell (2 texels a cell).
    f = parvo.procedural("checker", 16)
    assert f.shape == (16, 16, 3) and f.dtype == np.float32
    a, b = np.float32(0.8), np.float32(0.2)
    np.testing.assert_array_equal(f[0, 0], [a, a, a])
    np.testing.assert_array_equal(f[0, 2], [b, b, b])
    np.testing.assert_array_equal(f[2, 0], [b, b, b])
    np.testing.assert_array_equal(f[3, 3], [a, a, a])
    assert set(np.unique(f)) == {a, b}
    s = parvo.procedural("checker", 16, srgb8=True)
    assert s.dtype == np.uint8
    np.testing.assert_array_equal(s, srgb8(f))
    assert (s[0, 0, 0], s[0, 2, 0]) == (231, 124)


def test_texels_straddling_cells_are_filtered():
    f = parvo.procedural("checker", 12)
    assert np.any((f > 0.2 + 1e-6) & (f < 0.8 - 1e-6))


def test_params_seed_and_determinism():
    a = parvo.procedural("noise", 32, octaves=3, seed=1)
    b = parvo.procedural("noise", 32, octaves=3, seed=1)
    c = parvo.procedural("noise", 32, octaves=3, seed=2)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.01
    d = parvo.procedural("stripes", 32, color_a=[1, 0, 0], color_b=np.array([0, 0, 1.0]))
    assert d[..., 1].max() == 0.0  # no green in red/blue stripes


def test_tileable_noise_wraps_without_a_seam():
    t = parvo.procedural("noise", 64, scale=5.3, tileable=True)
    seam = np.abs(t[:, -1] - t[:, 0]).mean()
    inner = np.abs(np.diff(t, axis=1)).mean()
    assert seam <= 1.5 * inner + 1e-3
    plain = parvo.procedural("noise", 64, scale=5.3)
    assert np.abs(plain[:, -1] - plain[:, 0]).mean() > 3 * np.abs(np.diff(plain, axis=1)).mean()


def test_solid_kinds_warn():
    with pytest.warns(UserWarning, match="solid texture"):
        parvo.procedural("marble", 8, space="solid")


def test_errors_name_the_kind_and_field():
    with pytest.raises(ValueError, match="unknown procedural kind `plaid`"):
        parvo.procedural("plaid", 8)
    with pytest.raises(ValueError, match="octavs"):
        parvo.procedural("noise", 8, octavs=3)
    with pytest.raises(ValueError, match="size 0 is outside 1 to 16384"):
        parvo.procedural("noise", 0)
    with pytest.raises(ValueError, match="size 20000 is outside"):
        parvo.procedural("noise", 20000)
    with pytest.raises(ValueError):
        parvo.procedural("noise", -1)
    with pytest.raises(ValueError, match="cannot set `kind`"):
        parvo._parvo.procedural("noise", 8, {"kind": "wood"})
    with pytest.raises(TypeError):
        parvo.procedural("noise", 8, octaves=object())


def test_same_bytes_as_the_cli(tmp_path, cli):
    out = tmp_path / "m.png"
    subprocess.run(
        [cli, "texture", "marble", "--size", "48", "-o", str(out), "--set", "octaves=3",
         "--seed", "7"],
        check=True, capture_output=True,
    )
    with pytest.warns(UserWarning, match="solid"):  # marble is solid by default, as the CLI says
        ours = parvo.procedural("marble", 48, srgb8=True, octaves=3, seed=7)
    np.testing.assert_array_equal(parvo.read_image(out), ours)
