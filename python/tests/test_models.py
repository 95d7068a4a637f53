"""Models (OBJ/MTL, glTF, GLB): on stage as `parvo render MODEL`, and as scene objects."""

import subprocess

import numpy as np
import pytest

import parvo
from conftest import shared_assets

# Every test taking `models` runs twice: on models it writes (a textured box
# GLB, a two-material box OBJ, an OBJ without faces; see conftest.py) and on
# the shared BoxTextured.glb, box.obj and bad/empty.obj (skipped on a bare clone).


def test_the_shared_assets_are_there():
    assets = shared_assets()
    for f in ("gltf/BoxTextured.glb", "obj/box.obj", "bad/empty.obj"):
        assert (assets / f).is_file(), f"{f} missing in {assets}"


def test_model_paths_render_on_stage(models):
    img = parvo.render(models.glb, width=64, height=48)
    assert img.shape == (48, 64, 3)
    assert img.max() > 0.2  # the box is lit
    staged = parvo.Scene.from_model(models.glb, width=64, height=48)
    np.testing.assert_array_equal(parvo.render(staged), img)
    side = parvo.render(parvo.Scene.from_model(models.obj, "side", 40, 30))
    assert side.shape == (30, 40, 3) and side.max() > 0.1


def test_model_on_stage_is_the_clis(models, tmp_path, cli):
    out = tmp_path / "box.png"
    subprocess.run(
        [cli, "render", str(models.glb), "-o", str(out), "--width", "64", "--height", "48",
         "--view", "30,20"],
        check=True, capture_output=True,
    )
    ours = parvo.render(parvo.Scene.from_model(models.glb, "30,20", 64, 48), srgb8=True)
    np.testing.assert_array_equal(parvo.read_image(out), ours)


def test_array_mesh_after_a_model_is_placed_by_its_tag(models):
    quad = np.array([[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], float)
    # box.obj has two parts: the model object becomes two scene objects.
    s = parvo.Scene.from_model(models.obj, width=48, height=36)
    s.add_material("floor", diffuse=[0.2, 0.6, 0.2])
    s.add_mesh("floor", quad, [[0, 1, 2], [0, 2, 3]], translate=[0, -0.5, 0], scale=2, name="floor")
    text = s.to_toml().replace(
        'mesh = { positions = [[0.0, 0.0, 0.0]] }',
        'mesh = { positions = [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], indices = [[0, 1, 2], [0, 2, 3]] }',
    )
    assert "indices" in text
    r = s.resolve()
    assert "floor" in r.object_names
    assert len(r.object_names) == 3 and r.object_names[2] == "floor"
    np.testing.assert_array_equal(parvo.render(s), parvo.render(parvo.Scene.from_toml(text)))


def test_model_errors(models):
    with pytest.raises(ValueError, match="view `north`"):
        parvo.Scene.from_model(models.glb, "north")
    with pytest.raises(ValueError, match="no perspective camera"):
        parvo.Scene.from_model(models.obj, "camera")
    with pytest.raises(FileNotFoundError, match="missing.glb"):
        parvo.render("missing.glb")
    assert models.empty_obj.is_file()
    with pytest.raises(ValueError, match="empty.obj"):
        parvo.Scene.from_model(models.empty_obj)


def test_loader_warnings_become_python_warnings(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 0.5 0.5 0.5\nmap_Kd missing_texture.png\n")
    (tmp_path / "t.obj").write_text(
        "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    )
    with pytest.warns(UserWarning, match="missing_texture.png"):
        img = parvo.render(parvo.Scene.from_model(tmp_path / "t.obj", "front", 16, 16))
    assert img.shape == (16, 16, 3)
    # A scene file with the model as an object warns the same way.
    (tmp_path / "s.toml").write_text('[[objects]]\nfile = "t.obj"\n')
    with pytest.warns(UserWarning, match="missing_texture.png"):
        parvo.Scene.load(tmp_path / "s.toml")
