"""The examples in examples/python/ run and write what they say."""

import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


@pytest.mark.parametrize(
    "script, outputs",
    [
        ("render_to_png.py", ["spheres.png", "plane_ewa.png", "built.png"]),
        ("sample_texture.py", ["floor_nearest.png", "floor_ewa.png", "level3_box.png", "noise.png"]),
    ],
)
def test_example_runs(tmp_path, script, outputs):
    path = EXAMPLES / script
    assert path.is_file()
    subprocess.run([sys.executable, str(path), str(tmp_path)], check=True, capture_output=True)
    for name in outputs:
        assert (tmp_path / name).stat().st_size > 100, name
