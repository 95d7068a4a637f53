"""Bad input is refused with a clear exception, never a crash: absurd array
shapes, non-finite data, out-of-range settings, missing paths."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import parvo
from conftest import REPO, SCENES

SPHERES = SCENES / "bench" / "phong_spheres.toml"


def test_arrays_over_the_file_limit_are_refused_before_allocating():
    # A zero-stride view: 8 GiB to NumPy, no memory behind it.
    huge = np.broadcast_to(np.uint8(0), (2**17, 2**15, 2))
    with pytest.raises(ValueError, match=r"limit exceeded: an image array of shape \[131072, 32768, 2\]"):
        parvo.Texture.from_array(huge)
    with pytest.raises(ValueError, match="limit exceeded"):
        parvo.Texture.from_array(np.broadcast_to(np.float32(0), (2**16, 2**15, 1)))


PEAK = textwrap.dedent(
    """
    import resource, sys
    import numpy as np
    import parvo
    shape = tuple(int(x) for x in sys.argv[1:])
    a = np.full(shape, 7, np.uint8)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = parvo.Texture.from_array(a)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print((after - before) * 1024 / a.nbytes, t.level_count)
    """
)


@pytest.mark.parametrize("shape", [(1, 2**26), (2**24, 1), (2048, 2**15)])
def test_the_pyramid_needs_memory_in_proportion_to_its_texels(shape):
    # A 1 x 2^26 row once took 16x its size in tap tables and row buffers
    # (1 x 2^31: 8 GiB, then an abort). Now: the copy of level 0 and the
    # levels (1x and 1x for a row), plus blocks of fixed size.
    out = subprocess.run(
        [sys.executable, "-c", PEAK, *map(str, shape)], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    ratio = float(out.stdout.split()[0])
    assert ratio < 3.0, f"peak {ratio:.2f}x the input for {shape}"


def test_an_allocation_that_fails_is_a_memory_error():
    # Under an address-space limit of 1.5 GiB, the 2 GiB copy of level 0
    # cannot be made: MemoryError, not an abort.
    code = textwrap.dedent(
        """
        import resource
        import numpy as np
        import parvo
        resource.setrlimit(resource.RLIMIT_AS, (3 << 29, 3 << 29))
        try:
            parvo.Texture.from_array(np.broadcast_to(np.uint8(1), (1, 2**31)))
        except MemoryError as e:
            print("MemoryError", e)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("MemoryError"), out.stdout + out.stderr


def test_non_finite_texels_are_refused_with_their_index():
    a = np.zeros((4, 5, 3), np.float32)
    a[2, 3, 1] = np.nan
    with pytest.raises(ValueError, match=r"sample \[2, 3, 1\] is NaN"):
        parvo.Texture.from_array(a)
    b = np.zeros((4, 5), np.float64)
    b[1, 4] = -np.inf
    with pytest.raises(ValueError, match=r"sample \[1, 4\] is -inf"):
        parvo.Texture.from_array(b)
    with pytest.raises(ValueError, match="beyond the float32 range"):
        parvo.Texture.from_array(np.full((2, 2), 1e300))
    s = parvo.Scene(8, 8)
    with pytest.raises(ValueError, match=r"sample \[0, 0, 0\] is NaN"):
        s.add_texture("t", np.full((2, 2, 3), np.nan, np.float32))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(max_aniso=0), "max_aniso 0: expected 1 to 1024"),
        (dict(max_aniso=-1), "max_aniso -1: expected 1 to 1024"),
        (dict(max_aniso=float("nan")), "max_aniso NaN: expected 1 to 1024"),
        (dict(lod_bias=float("nan")), "lod_bias NaN"),
        (dict(min_lod=-1), "min_lod -1"),
        (dict(max_lod=float("nan")), "max_lod NaN"),
        (dict(border=(0, 0, float("inf"), 0)), "border"),
        (dict(threads=0), "threads 0: must be at least 1"),
    ],
)
def test_bad_sampler_settings_are_named(kwargs, message):
    t = parvo.Texture.from_array(np.zeros((4, 4), np.uint8))
    with pytest.raises(ValueError, match=message):
        t.sample(0.5, 0.5, **kwargs)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(max_aniso=0), "max_aniso 0"),
        (dict(max_aniso=-1), "max_aniso -1"),
        (dict(max_aniso=float("nan")), "max_aniso nan: expected a finite number"),
        (dict(width=32.7), "width 32.7: expected a whole number"),
        (dict(spp=float("inf")), "spp inf: expected a whole number"),
    ],
)
def test_bad_render_options_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        parvo.render(SPHERES, **kwargs)


def test_whole_floats_and_numpy_integers_are_counts():
    img = parvo.render(SPHERES, width=np.int64(8), height=6.0, spp=1)
    assert img.shape == (6, 8, 3)
    with pytest.raises(ValueError, match="width 32.7"):
        parvo.Scene(32.7, 32)
    with pytest.raises(TypeError, match="height"):
        parvo.Scene(32, "tall")


def test_bad_shapes_in_scenes_are_named():
    s = parvo.Scene(16, 16)
    s.add_material("m", diffuse=[1, 1, 1])
    s.add_sphere("m", radius=-1)
    s.add_point_light([2, 3, 4])
    with pytest.raises(ValueError, match=r"objects\[0\].sphere.radius.*-1: expected a positive number"):
        s.resolve()


def test_a_str_is_always_a_path(tmp_path):
    os.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"renders\[1\].toml"):
        parvo.render("renders[1].toml")
    with pytest.raises(FileNotFoundError, match="Scene.from_toml"):
        parvo.render("[image]\nwidth = 4\n")
    with pytest.raises(FileNotFoundError):
        parvo.Scene.load(tmp_path / "a=b.toml")
    with pytest.raises(FileNotFoundError):
        parvo.Texture.open(tmp_path / "missing.png")
    with pytest.raises(FileNotFoundError):
        parvo.read_image("missing.exr")
    # An existing file whose name looks like TOML is a file.
    odd = tmp_path / "renders[1]=x.toml"
    odd.write_text("[image]\nwidth = 4\nheight = 2\n")
    assert parvo.render(odd).shape == (2, 4, 3)
    assert parvo.render(str(odd)).shape == (2, 4, 3)
    os.chdir(REPO)
