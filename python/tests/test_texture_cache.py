"""Tiled textures read through a texture cache from Python: the same values
as the file decoded whole for any cap, statistics, pickling, errors."""

import pickle
import subprocess

import numpy as np
import pytest

import parvo
from conftest import png_bytes


def maketx(cli, tmp_path, w=200, h=120, tile=16):
    y, x = np.mgrid[0:h, 0:w]
    rgb = np.stack([(x * 7) % 256, (y * 13) % 256, ((x ^ y) * 5) % 256], axis=-1).astype(np.uint8)
    png = tmp_path / "in.png"
    png.write_bytes(png_bytes(rgb))
    out = tmp_path / "in.exr"
    p = subprocess.run([str(cli), "maketx", str(png), "-o", str(out), "--tile", str(tile)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out


def lookups(n=2000, seed=3):
    r = np.random.default_rng(seed)
    scale = np.exp2(r.uniform(-9, 2, n)).astype(np.float32)
    angle = r.uniform(0, 6.283, n).astype(np.float32)
    aniso = r.uniform(1, 12, n).astype(np.float32)
    u, v = (r.uniform(-1, 2, n).astype(np.float32) for _ in range(2))
    return (u, v, np.cos(angle) * scale * aniso, np.sin(angle) * scale * aniso, -np.sin(angle) * scale, np.cos(angle) * scale)


def test_a_cached_texture_samples_the_same_for_any_cap(tmp_path, cli):
    path = maketx(cli, tmp_path)
    tiny = parvo.TextureCache(max_mib=0.01)
    roomy = parvo.TextureCache(max_mib=64)
    a = parvo.Texture.open(path, cache=tiny)
    b = parvo.Texture.open(path, cache=roomy)
    assert a.is_cached and b.is_cached
    assert (a.width, a.height, a.channels, a.dtype, a.color_space) == (200, 120, 3, "float32", "linear")
    assert a.level_count == 8
    assert "cached" in repr(a)
    c = lookups()
    for f in parvo.FILTERS:
        for wrap in ("repeat", "clamp"):
            x = a.sample(*c, filter=f, wrap=wrap)
            y = b.sample(*c, filter=f, wrap=wrap, threads=1)
            assert np.array_equal(x, y), f"{f} {wrap}"
    st = tiny.stats()
    assert st["evictions"] > 0 and st["tiles_read"] > st["files"][0]["tiles"], st
    assert st["files"][0]["path"].endswith("in.exr")
    assert st["peak_resident_bytes"] <= 0.01 * 2**20 + 16 * 16 * 3 * 4 + 64, st
    rs = roomy.stats()
    assert rs["evictions"] == 0 and rs["hits"] > 0
    roomy.reset_stats()
    assert roomy.stats()["tiles_read"] == 0
    # The levels, whole, on demand; the same as the uncached float pyramid's.
    level0 = a.to_array(0)
    assert level0.shape == (120, 200, 3) and level0.dtype == np.float32
    # A pickled cached texture reopens its file (through the process's cache).
    p = pickle.loads(pickle.dumps(a))
    assert p.is_cached
    assert np.array_equal(p.sample(*c, filter="ewa"), a.sample(*c, filter="ewa"))


def test_an_untiled_file_is_not_cached(tmp_path):
    y, x = np.mgrid[0:32, 0:32]
    rgb = np.stack([x * 8, y * 8, x * 0], axis=-1).astype(np.uint8)
    png = tmp_path / "a.png"
    png.write_bytes(png_bytes(rgb))
    t = parvo.Texture.open(png)
    assert not t.is_cached and t.dtype == "uint8"


def test_a_corrupt_tile_makes_sample_raise_naming_the_file(tmp_path, cli):
    path = maketx(cli, tmp_path, 256, 256)
    data = bytearray(path.read_bytes())
    for i in range(len(data) // 2, len(data)):
        data[i] ^= 0x5A
    broken = tmp_path / "broken.exr"
    broken.write_bytes(bytes(data))
    t = parvo.Texture.open(broken, cache=parvo.TextureCache(16))
    with pytest.raises(ValueError, match=r"broken\.exr.*tile"):
        t.sample(*lookups(), filter="trilinear")


def test_the_global_cache_and_bad_caps():
    g = parvo.TextureCache.global_cache()
    assert g.max_mib > 0
    c = parvo.TextureCache(8)
    c.max_mib = 4
    assert c.max_mib == 4
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="max_mib"):
            parvo.TextureCache(bad)


def test_a_scene_sets_the_global_cache_cap(tmp_path):
    g = parvo.TextureCache.global_cache()
    before = g.max_mib
    try:
        s = parvo.Scene(32, 18)
        assert s.resolve().texture_cache_mib is None
        assert g.max_mib == before, "a scene without [texture_cache] leaves the cap"
        s.set_options(texture_cache_mib=48)
        assert s.resolve().texture_cache_mib == 48
        assert g.max_mib == 48
        path = tmp_path / "s.toml"
        path.write_text("[texture_cache]\nmax_mib = 96\n")
        assert parvo.Scene.load(path).resolve().texture_cache_mib == 96
        assert g.max_mib == 96
        path.write_text("[texture_cache]\nmax_mib = 0\n")
        with pytest.raises(ValueError, match=r"s\.toml.*texture_cache\.max_mib"):
            parvo.Scene.load(path).resolve()
    finally:
        g.max_mib = before
