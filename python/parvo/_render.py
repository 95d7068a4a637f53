"""Rendering: :func:`render` of a :class:`~parvo.Scene`, a scene file, a
model file or scene text to an array."""

from __future__ import annotations

import errno
import os
from typing import Any, Optional, Union

import numpy as np

from . import _parvo
from ._common import PathLike, _finite, _threads, _u32
from ._scene import _MODEL_EXTENSIONS, Scene


def _resolve(scene: Any) -> Any:
    if isinstance(scene, Scene):
        return scene.resolve()
    if isinstance(scene, _parvo.ResolvedScene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        # A str is always a path: scene text goes through Scene.from_toml.
        path = os.fspath(scene)
        if not isinstance(path, str):
            raise TypeError(f"render: expected a str path, got {type(path).__name__}")
        if not os.path.exists(path):
            hint = ""
            if any(c in path for c in "\n="):
                hint = " (for scene text, use parvo.Scene.from_toml(text))"
            raise FileNotFoundError(errno.ENOENT, f"no such scene or model file{hint}", path)
        if path.lower().endswith(_MODEL_EXTENSIONS):
            return Scene.from_model(path).resolve()
        return _parvo.load_scene(path)
    raise TypeError(
        "render: expected a Scene, or a scene or model file path (str or os.PathLike), "
        f"got {type(scene).__name__} (for scene text, use parvo.Scene.from_toml(text))"
    )


def render(
    scene: Union[Scene, PathLike, Any],
    width: Optional[int] = None,
    height: Optional[int] = None,
    spp: Optional[int] = None,
    threads: Optional[int] = None,
    srgb8: bool = False,
    *,
    filter: Optional[str] = None,
    max_aniso: Optional[float] = None,
    debug: Optional[str] = None,
) -> np.ndarray:
    """Renders ``scene`` (a :class:`Scene`, or the path of a scene file or a
    model file (.obj, .gltf, .glb: see :meth:`Scene.from_model`); a ``str``
    is always a path, scene text goes through :meth:`Scene.from_toml`) and
    returns an (H, W, 3) array: float32 linear RGB
    (not clamped at output, as EXR output; lit colours are clamped per
    sample), or with ``srgb8=True`` uint8 encoded as the
    scene's ``image.encoding`` says (sRGB by default: the bytes of PNG
    output).

    ``width``, ``height``, ``spp``, ``filter`` (every texture) and
    ``max_aniso`` override the scene as the CLI's options do; ``threads``
    runs the render on a pool of that many workers (default: all cores);
    ``debug`` is a false-colour view (:data:`DEBUG_VIEWS`). The GIL is
    released while rendering; concurrent calls run concurrently (each on
    its own pool); Ctrl-C stops a render within milliseconds with
    ``KeyboardInterrupt``.
    """
    threads = _threads(threads)
    resolved = _resolve(scene)
    return _parvo.render(
        resolved,
        _u32("width", width),
        _u32("height", height),
        _u32("spp", spp),
        threads,
        bool(srgb8),
        filter,
        _finite("max_aniso", max_aniso),
        debug,
    )
