"""parvo.render: inputs, outputs, overrides, threads, the GIL, errors."""

import subprocess
import threading

import numpy as np
import pytest

import parvo
from conftest import REPO, SCENES, srgb8

SPHERES = SCENES / "bench" / "phong_spheres.toml"


def lit_plane(width=16, height=12, m_diff=(0.5, 0.25, 0.125)):
    """A plane filling the view from above, lit head-on by a directional
    light, no ambient, no specular: every pixel is exactly m_diff
    (i_tot = m_diff * s_diff * max(n.l, 0) with n = l = +y)."""
    s = parvo.Scene(width, height, ambient=[0, 0, 0])
    s.set_camera(eye=[0, 5, 0], target=[0, 0, 0], up=[0, 0, -1], fov_y=30)
    s.add_material("m", diffuse=list(m_diff), specular=[0, 0, 0])
    s.add_plane("m", size=[100, 100])
    s.add_directional_light([0, 1, 0])
    return s


def test_head_on_lit_plane_is_its_diffuse_colour():
    img = parvo.render(lit_plane())
    assert img.shape == (12, 16, 3)
    assert img.dtype == np.float32
    np.testing.assert_array_equal(img, np.broadcast_to(np.float32([0.5, 0.25, 0.125]), img.shape))


def test_srgb8_is_the_exact_encoding_of_the_float_image():
    img = parvo.render(lit_plane())
    img8 = parvo.render(lit_plane(), srgb8=True)
    assert img8.dtype == np.uint8
    np.testing.assert_array_equal(img8, srgb8(img))
    # Hand values: 0.5 -> 188, 0.25 -> 137, 0.125 -> 99.
    np.testing.assert_array_equal(img8[0, 0], [188, 137, 99])


def test_file_path_text_and_scene_objects_render_the_same():
    a = parvo.render(SPHERES, width=64, height=48)
    b = parvo.render(str(SPHERES), width=64, height=48)
    c = parvo.render(parvo.Scene.load(SPHERES), width=64, height=48)
    d = parvo.render(
        parvo.Scene.from_toml(SPHERES.read_text(), base_dir=SPHERES.parent), width=64, height=48
    )
    assert a.shape == (48, 64, 3)
    assert a.max() > 0.1  # the spheres are there
    for x in (b, c, d):
        np.testing.assert_array_equal(a, x)


def test_toml_text_goes_through_from_toml():
    text = """
[image]
width = 8
height = 4
background = [0.25, 0.5, 1.0]
"""
    img = parvo.render(parvo.Scene.from_toml(text))
    assert img.shape == (4, 8, 3)
    np.testing.assert_array_equal(img, np.broadcast_to(np.float32([0.25, 0.5, 1.0]), img.shape))


def test_overrides_change_size_and_not_the_scene():
    s = parvo.Scene.load(SPHERES)
    small = parvo.render(s, width=40, height=30, spp=4)
    assert small.shape == (30, 40, 3)
    assert s.resolve().width != 40
    # Overriding with the scene's own values is the same as not overriding.
    r = s.resolve()
    np.testing.assert_array_equal(
        parvo.render(s, width=r.width, height=r.height), parvo.render(s)
    )


def test_filter_override_changes_textured_render():
    scene = SCENES / "bench" / "plane_grazing.toml"
    a = parvo.render(scene, width=64, height=48, filter="nearest")
    b = parvo.render(scene, width=64, height=48, filter="ewa", max_aniso=8)
    assert a.shape == b.shape == (48, 64, 3)
    assert np.abs(a - b).max() > 0.05


def test_threads_do_not_change_the_image():
    one = parvo.render(SPHERES, width=96, height=64, threads=1)
    two = parvo.render(SPHERES, width=96, height=64, threads=2)
    default = parvo.render(SPHERES, width=96, height=64)
    np.testing.assert_array_equal(one, two)
    np.testing.assert_array_equal(one, default)


def test_debug_views():
    uv = parvo.render(SCENES / "bench" / "plane_grazing.toml", width=32, height=24, debug="uv")
    assert uv.shape == (24, 32, 3)
    assert set(parvo.DEBUG_VIEWS) >= {"off", "uv", "mip-level"}
    with pytest.raises(ValueError, match="debug `nope`: expected one of off"):
        parvo.render(SPHERES, width=8, height=8, debug="nope")


def test_render_releases_the_gil():
    # While another thread renders, this thread keeps running. With the GIL
    # held, the main thread would not get past `started.wait()` before the
    # render finished, and would count (almost) nothing.
    scene = parvo.Scene.load(SPHERES)
    scene.resolve()
    started = threading.Event()
    done = threading.Event()

    def work():
        started.set()
        parvo.render(scene, width=320, height=240, spp=16)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    count = 0
    while not done.is_set():
        count += 1
    t.join()
    assert count > 1000


@pytest.mark.parametrize(
    "kwargs, exc, message",
    [
        (dict(width=0), ValueError, "image 0x"),
        (dict(width=100000), ValueError, "limit exceeded: image 100000x"),
        (dict(spp=100000), ValueError, "limit exceeded: 100000 samples per pixel"),
        (dict(width=-3), ValueError, "width -3"),
        (dict(threads=0), ValueError, "threads 0: must be at least 1"),
        (dict(filter="cubic"), ValueError, "filter `cubic`: expected one of nearest"),
        (dict(max_aniso=0.5), ValueError, "max_aniso 0.5: expected 1 to 1024"),
    ],
)
def test_bad_options_raise(kwargs, exc, message):
    with pytest.raises(exc, match=message):
        parvo.render(SPHERES, **kwargs)


def test_bad_scenes_raise_with_file_and_place(tmp_path):
    with pytest.raises(FileNotFoundError, match="no_such_scene.toml"):
        parvo.render(tmp_path / "no_such_scene.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[image]\nwidht = 10\n")
    with pytest.raises(ValueError, match=r"bad.toml:line 2, column 1 \(`widht = 10`\): unknown field `widht`"):
        parvo.render(bad)
    with pytest.raises(ValueError, match="expected a finite number, found NaN"):
        parvo.render(parvo.Scene.from_toml("[camera]\nfov_y = nan\n"))
    with pytest.raises(TypeError):
        parvo.render(42)


def test_error_messages_are_the_clis(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text('[materials.m]\n[[objects]]\nmaterial = "nope"\nsphere = {}\n')
    out = subprocess.run(
        [cli, "render", str(bad), "-o", str(tmp_path / "x.png")],
        capture_output=True, text=True, cwd=REPO,
    )
    assert out.returncode == 1
    with pytest.raises(ValueError) as e:
        parvo.render(bad)
    assert out.stderr.strip() == f"parvo: error: {e.value}"
    assert "no material named `nope`" in str(e.value)
