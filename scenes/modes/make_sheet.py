#!/usr/bin/env python3
"""Renders every scene of scenes/modes/ with `parvo` and composes the
contact sheet docs/img/modes_sheet.png, plus one small PNG per mode
(docs/img/modes_NAME.png). Needs Pillow (`pip install pillow`).

    cargo build --release -p parvo-cli
    python3 scenes/modes/make_sheet.py [--parvo target/release/parvo]
"""

import argparse
import pathlib
import subprocess
import tempfile

from PIL import Image, ImageDraw

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Sheet order and captions: the lecture's numbering.
MODES = [
    ("replace", "1 replace"),
    ("modulate", "2 modulate"),
    ("diffuse", "3 diffuse"),
    ("specular", "4 specular + shininess"),
    ("alpha", "5 alpha: cut-out + glass"),
    ("bump", "6 bump"),
    ("normal", "6 normal map"),
    ("light", "7 projector light"),
    ("displacement", "8 displacement"),
    ("combined", "combined"),
]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parvo", default=str(ROOT / "target/release/parvo"))
    ap.add_argument("--tile-width", type=int, default=320)
    args = ap.parse_args()
    out_dir = ROOT / "docs/img"
    tiles = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, caption in MODES:
            scene = ROOT / "scenes/modes" / f"{name}.toml"
            if not scene.exists():
                print(f"skipping {name}: no {scene}")
                continue
            png = pathlib.Path(tmp) / f"{name}.png"
            subprocess.run([args.parvo, "render", str(scene), "-o", str(png)], check=True)
            im = Image.open(png).convert("RGB")
            im.save(out_dir / f"modes_{name}.png", optimize=True)
            w = args.tile_width
            # Centre-crop to the common 16:10 aspect, then scale.
            cw = min(im.width, round(im.height * 1.6))
            ch = min(im.height, round(cw / 1.6))
            x0, y0 = (im.width - cw) // 2, (im.height - ch) // 2
            tile = im.crop((x0, y0, x0 + cw, y0 + ch)).resize((w, round(w / 1.6)), Image.LANCZOS)
            draw = ImageDraw.Draw(tile)
            draw.rectangle([0, 0, w, 16], fill=(0, 0, 0))
            draw.text((4, 2), caption, fill=(255, 255, 255))
            tiles.append(tile)
    cols = 5
    w = args.tile_width
    h = max(t.height for t in tiles)
    rows = (len(tiles) + cols - 1) // cols
    sheet = Image.new("RGB", (cols * w, rows * h), (0, 0, 0))
    for i, t in enumerate(tiles):
        sheet.paste(t, ((i % cols) * w, (i // cols) * h))
    sheet.save(out_dir / "modes_sheet.png", optimize=True)
    print(f"wrote {out_dir / 'modes_sheet.png'} ({len(tiles)} modes)")


if __name__ == "__main__":
    main()
