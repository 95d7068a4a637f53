"""parvo (*multum in parvo*): a fast, deterministic CPU renderer and texture
toolkit, from Python.

A thin layer over the parvo Rust library (the same code as the ``parvo``
command line tool): render scenes to NumPy arrays, build scenes in code,
sample textures with the lecture's filters (nearest, bilinear, trilinear,
footprint assembly, EWA) over NumPy arrays, bake procedural textures.

    >>> import parvo
    >>> img = parvo.render("scenes/showcase.toml", width=320, height=180)
    >>> img.shape, img.dtype
    ((180, 320, 3), dtype('float32'))

Errors are Python exceptions carrying the library's messages (the ones the
CLI prints): ``OSError`` for files that cannot be read or written,
``ValueError`` for bad parameters, scenes, limits and undecodable files.
"""

from __future__ import annotations

# What is where: _common (argument normalisation), _names (the library's
# name lists), _image (image files, Image, to_srgb8, to_pil), _compare
# (compare), _texture (Texture), _cache (TextureCache), _procedural
# (procedural), _mesh (Mesh), _scene (Scene, layer), _render (render);
# _parvo is the native module (crates/parvo-py).
from . import _parvo
from ._common import PathLike, Vec
from ._compare import Comparison, compare
from ._image import Image, read_image, save_image, to_pil, to_srgb8
from ._mesh import Mesh
from ._names import DEBUG_VIEWS, FILTERS, PROCEDURAL_KINDS, TEXTURE_MODES, WRAPS
from ._procedural import procedural
from ._render import render
from ._scene import ResolvedScene, Scene, layer
from ._cache import TextureCache
from ._texture import Texture

__all__ = [
    "Comparison",
    "DEBUG_VIEWS",
    "FILTERS",
    "Image",
    "Mesh",
    "PROCEDURAL_KINDS",
    "ResolvedScene",
    "Scene",
    "TEXTURE_MODES",
    "Texture",
    "TextureCache",
    "WRAPS",
    "compare",
    "layer",
    "procedural",
    "read_image",
    "render",
    "save_image",
    "to_pil",
    "to_srgb8",
]

__version__: str = _parvo.__version__

# The public classes and functions belong to the package: their reprs,
# pickles and documentation say `parvo.X`, as before the package was split
# into modules.
for _public in (
    Comparison, Image, Mesh, Scene, Texture, TextureCache, compare, layer, procedural, read_image, render,
    save_image, to_pil, to_srgb8,
):
    _public.__module__ = __name__
del _public
