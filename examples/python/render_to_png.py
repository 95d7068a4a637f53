"""Render scenes to NumPy arrays and PNG files with parvo.

    pip install ./python            # once, from the repository root
    python examples/python/render_to_png.py [OUT_DIR]

Writes three images: a scene file rendered as it is, the same scene at
another size with another texture filter, and a scene built in code from
primitives, a procedural texture, a texture made from a NumPy array and a
mesh made from NumPy arrays.
"""

import sys
from pathlib import Path

import numpy as np

import parvo

REPO = Path(__file__).resolve().parents[2]
out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out.mkdir(parents=True, exist_ok=True)

# 1. A scene file: float32 linear RGB, or the PNG's sRGB bytes with srgb8=True.
img = parvo.render(REPO / "scenes" / "bench" / "phong_spheres.toml", srgb8=True)
parvo.save_image(img, out / "spheres.png")
print("spheres.png", img.shape, img.dtype)

# 2. Overrides, as the CLI's options: size, samples per pixel, filter, threads.
lin = parvo.render(
    REPO / "scenes" / "bench" / "plane_grazing.toml",
    width=480, height=270, spp=4, filter="ewa", max_aniso=16, threads=2,
)
parvo.save_image(lin, out / "plane_ewa.png")  # linear float -> exact sRGB8
print("plane_ewa.png", lin.shape, lin.dtype, "mean linear", float(lin.mean()))

# 3. A scene built in code.
scene = parvo.Scene(480, 320, spp=4, background=[0.02, 0.02, 0.03])
scene.set_camera(eye=[0, 2.2, 4.5], target=[0, 0.4, 0], fov_y=40)
scene.add_texture("marble", procedural={"kind": "marble", "space": "solid", "scale": 2})
stripes = np.zeros((64, 64, 3), np.float32)
stripes[:, ::8] = [0.9, 0.6, 0.1]  # a linear float texture from NumPy
scene.add_texture("stripes", parvo.Texture.from_array(stripes), filter="fpa")
scene.add_material("stone", diffuse=[1, 1, 1], specular=[0.4, 0.4, 0.4], shininess=40,
                   layers=[parvo.layer("marble")])
scene.add_material("floor", diffuse=[0.8, 0.8, 0.8],
                   layers=[parvo.layer("stripes", "diffuse", scale=[6, 6])])
scene.add_material("gold", diffuse=[0.8, 0.6, 0.2], specular=[1, 0.9, 0.6], shininess=60)
scene.add_plane("floor", size=[8, 8])
scene.add_sphere("stone", radius=0.7, center=[-0.9, 0.7, 0])
scene.add_torus("gold", 0.45, 0.15, translate=[0.9, 0.15, 0.3])
# A tetrahedron from arrays (normals computed from the faces).
pos = np.array([[0, 0, 0], [0.6, 0, 0], [0.3, 0, 0.5], [0.3, 0.5, 0.17]])
scene.add_mesh("gold", pos, [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]], translate=[0.2, 0, 1.2])
scene.add_point_light([3, 5, 4], s_diff=[0.9, 0.9, 0.9])
scene.add_directional_light([-1, 1, 0.5], s_diff=[0.2, 0.2, 0.25], s_spec=[0, 0, 0])
built = scene.render(srgb8=True)
parvo.save_image(built, out / "built.png")
print("built.png", built.shape, scene.triangle_count, "triangles")

# In Jupyter, parvo.Image(array) displays itself (_repr_png_).
parvo.Image(built)
