"""Sample a texture over NumPy arrays with parvo's filters.

    pip install ./python            # once, from the repository root
    python examples/python/sample_texture.py [OUT_DIR]

Looks at a brick texture along a receding floor: every pixel's texture
coordinate and its derivatives (the pixel footprint) are computed in NumPy,
then the texture is sampled with nearest, trilinear and EWA filtering in one
vectorised call each. Also writes the mip pyramid and a baked procedural.
"""

import sys
from pathlib import Path

import numpy as np

import parvo

REPO = Path(__file__).resolve().parents[2]
out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out.mkdir(parents=True, exist_ok=True)

tex = parvo.Texture.open(REPO / "examples" / "images" / "bricks_512.png")
print(tex, f"{tex.nbytes / 2**20:.2f} MiB with its pyramid")

# A floor seen at a grazing angle: screen (x, y) -> texture (u, v) = (x / y', 1 / y') * k,
# with the exact per-pixel derivatives of that mapping.
w, h = 512, 256
y, x = np.mgrid[0:h, 0:w].astype(np.float32) + 0.5
yp = (y + 8.0) / h  # distance to the horizon
k = 2.0
u = (x - w / 2) / (w * yp) * k
v = 1.0 / yp * k
dudx = np.full_like(u, k / (w * yp[:, :1]))
dvdx = np.zeros_like(u)
dudy = -(x - w / 2) / (w * yp**2) * k / h
dvdy = -1.0 / yp**2 * k / h

for f in ("nearest", "trilinear", "ewa"):
    rgba = tex.sample(u, v, dudx, dvdx, dudy, dvdy, filter=f, max_aniso=16)
    parvo.save_image(rgba[..., :3], out / f"floor_{f}.png")  # linear float -> sRGB PNG
    print(f"floor_{f}.png", rgba.shape, rgba.dtype)

# The pyramid: the lecture's 2x2 box in linear light, or a Kaiser-windowed sinc.
for k_, levels in (("box", tex.mipmap()), ("kaiser", tex.mipmap("kaiser"))):
    print(k_, [l.shape[:2] for l in levels])
    parvo.save_image(levels[3], out / f"level3_{k_}.png")

# A baked procedural texture (the bytes `parvo texture noise` writes).
noise = parvo.procedural("noise", 256, srgb8=True, octaves=6, seed=3, tileable=True)
parvo.save_image(noise, out / "noise.png")
print("noise.png", noise.shape, noise.dtype)
