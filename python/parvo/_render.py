"""Rendering: :func:`render` of a :class:`~parvo.Scene`, a scene file, a
model file or scene text to an array."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import numpy as np

from . import _parvo
from ._common import PathLike, _u32
from ._scene import _MODEL_EXTENSIONS, Scene


def _looks_like_path(s: str) -> bool:
    if os.path.isfile(s):
        return True
    return not any(c in s for c in "\n=[")


def _resolve(scene: Any) -> Any:
    if isinstance(scene, Scene):
        return scene.resolve()
    if isinstance(scene, _parvo.ResolvedScene):
        return scene
    if isinstance(scene, os.PathLike):
        scene = os.fspath(scene)
    if isinstance(scene, str):
        if _looks_like_path(scene):
            if scene.lower().endswith(_MODEL_EXTENSIONS):
                return Scene.from_model(scene).resolve()
            return _parvo.load_scene(scene)
        return _parvo.scene_from_toml(scene, "<string>", os.getcwd())
    raise TypeError(
        f"render: expected a Scene, a scene file path or scene text, got {type(scene).__name__}"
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
    """Renders ``scene`` (a :class:`Scene`, a scene file path, a model file
    (.obj, .gltf, .glb: see :meth:`Scene.from_model`), or scene text in
    TOML) and returns an (H, W, 3) array: float32 linear RGB
    (not clamped at output, as EXR output; lit colours are clamped per
    sample), or with ``srgb8=True`` uint8 encoded as the
    scene's ``image.encoding`` says (sRGB by default: the bytes of PNG
    output).

    ``width``, ``height``, ``spp``, ``filter`` (every texture) and
    ``max_aniso`` override the scene as the CLI's options do; ``threads``
    runs the render on a pool of that many workers (default: all cores);
    ``debug`` is a false-colour view (:data:`DEBUG_VIEWS`). The GIL is
    released while rendering.
    """
    if threads is not None:
        threads = int(threads)
        if threads < 1:
            raise ValueError("threads must be at least 1")
    resolved = _resolve(scene)
    return _parvo.render(
        resolved,
        _u32("width", width),
        _u32("height", height),
        _u32("spp", spp),
        threads,
        bool(srgb8),
        filter,
        None if max_aniso is None else float(max_aniso),
        debug,
    )
