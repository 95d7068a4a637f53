"""Image textures: :class:`Texture`, a mip pyramid sampled with the
library's filters over NumPy arrays."""

from __future__ import annotations

import math
import os
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from . import _parvo
from ._cache import TextureCache
from ._common import PathLike, _texels, _threads, _wraps


class Texture:
    """An image texture: level 0 and its mip pyramid (built once, in linear
    space), sampled with the library's filters.

    Make one with :meth:`Texture.from_array` or :meth:`Texture.open`.
    """

    __slots__ = ("_native",)

    def __init__(self, native: Any) -> None:
        if not isinstance(native, _parvo.Texture):
            raise TypeError("use Texture.from_array(...) or Texture.open(...)")
        self._native = native

    @classmethod
    def from_array(
        cls,
        array: Any,
        color_space: Optional[str] = None,
        *,
        kernel: str = "box",
        wrap: str = "repeat",
        wrap_u: Optional[str] = None,
        wrap_v: Optional[str] = None,
        alpha_coverage: Optional[float] = None,
    ) -> "Texture":
        """A texture from an (H, W) or (H, W, C) array, C = 1 (grey), 2
        (grey + alpha), 3 (RGB) or 4 (RGBA); row 0 is v = 0. A PIL image or
        any object with ``__array__`` works as well. Float samples must be
        finite (a ValueError names the first bad index); arrays over 4 GiB
        are refused before anything is allocated, as image files are.

        ``color_space``: ``"srgb"`` or ``"linear"``; by default uint8 and
        uint16 arrays are sRGB codes and float arrays linear, as for files.
        ``kernel`` (``"box"``, ``"kaiser"``, ``"lanczos"``), ``wrap`` and
        ``alpha_coverage`` control how the pyramid is built.
        """
        wu, wv = _wraps(wrap, wrap_u, wrap_v)
        return cls(
            _parvo.Texture.from_array(
                _texels(array), color_space, kernel, wu, wv, alpha_coverage
            )
        )

    @classmethod
    def open(
        cls,
        path: PathLike,
        color_space: Optional[str] = None,
        *,
        kernel: str = "box",
        wrap: str = "repeat",
        wrap_u: Optional[str] = None,
        wrap_v: Optional[str] = None,
        alpha_coverage: Optional[float] = None,
        cache: Optional[TextureCache] = None,
    ) -> "Texture":
        """A texture from a PNG, JPEG, OpenEXR or HDR file (8/16-bit files
        are sRGB, float files linear, unless ``color_space`` says).

        A tiled, mip-mapped OpenEXR file (``parvo maketx``, OpenImageIO's
        maketx) keeps its stored levels (the build options do not apply) and
        is read tile by tile through ``cache`` (default: the process's,
        :meth:`TextureCache.global_cache`): only its header is read now, and
        a tile that cannot be read later makes :meth:`sample` raise."""
        wu, wv = _wraps(wrap, wrap_u, wrap_v)
        native_cache = None if cache is None else cache._native
        return cls(
            _parvo.Texture.open(
                os.fspath(path), color_space, kernel, wu, wv, alpha_coverage, native_cache
            )
        )

    @property
    def is_cached(self) -> bool:
        """Whether the texture is read tile by tile through a texture cache."""
        return self._native.is_cached

    @property
    def width(self) -> int:
        """Width of level 0 in texels."""
        return self._native.width

    @property
    def height(self) -> int:
        """Height of level 0 in texels."""
        return self._native.height

    @property
    def channels(self) -> int:
        """Channels per texel (1 to 4)."""
        return self._native.channels

    @property
    def shape(self) -> Tuple[int, int, int]:
        """(height, width, channels) of level 0."""
        return (self.height, self.width, self.channels)

    @property
    def dtype(self) -> np.dtype:
        """The stored sample type (uint8, uint16 or float32)."""
        return np.dtype(self._native.dtype)

    @property
    def color_space(self) -> str:
        """``"srgb"`` or ``"linear"``."""
        return self._native.color_space

    @property
    def level_count(self) -> int:
        """Number of mip levels (down to 1x1)."""
        return self._native.level_count

    @property
    def nbytes(self) -> int:
        """Bytes of texel storage, all levels."""
        return self._native.nbytes

    def to_array(self, level: int = 0) -> np.ndarray:
        """Mip level ``level`` as an (h, w, C) array of the stored samples."""
        if level < 0:
            raise ValueError(f"level {level}: expected 0 to {self.level_count - 1}")
        return self._native.to_array(level)

    def levels(self) -> List[np.ndarray]:
        """Every level of the texture's own pyramid, level 0 first."""
        return [self._native.to_array(k) for k in range(self.level_count)]

    def mipmap(
        self,
        kernel: str = "box",
        *,
        wrap: str = "repeat",
        wrap_u: Optional[str] = None,
        wrap_v: Optional[str] = None,
        alpha_coverage: Optional[float] = None,
    ) -> List[np.ndarray]:
        """Builds a pyramid from level 0 with ``kernel`` (``"box"``: the
        lecture's 2x2 box, ``"kaiser"``, ``"lanczos"``) as ``parvo mipmap``
        does, and returns every level as an (h, w, C) array of the stored
        sample type, level 0 first, down to 1x1."""
        wu, wv = _wraps(wrap, wrap_u, wrap_v)
        return self._native.mipmap(kernel, wu, wv, alpha_coverage)

    def sample(
        self,
        u: Any,
        v: Any,
        dudx: Any = 0.0,
        dvdx: Any = 0.0,
        dudy: Any = 0.0,
        dvdy: Any = 0.0,
        *,
        filter: str = "trilinear",
        wrap: str = "repeat",
        wrap_u: Optional[str] = None,
        wrap_v: Optional[str] = None,
        max_aniso: float = 16.0,
        lod_bias: float = 0.0,
        min_lod: float = 0.0,
        max_lod: float = 1000.0,
        border: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
        threads: Optional[int] = None,
    ) -> np.ndarray:
        """Samples the texture at texture coordinates (u, v) with their
        screen derivatives (the pixel footprint), vectorised.

        The six arguments are scalars or arrays that broadcast together; the
        result has their shape plus a last axis of 4: linear RGBA with
        premultiplied alpha, float32. Coordinates are normalised (the
        texture spans [0, 1]²; texel (i, j) has its centre at
        ((i + ½)/w, (j + ½)/h)); derivatives are in the same units. Runs
        the library's batch sampler with the GIL released, on ``threads``
        workers (default: all cores; batches under 32768 samples run on the
        calling thread); the result does not depend on ``threads``.

        Coordinates and settings must be finite (a ValueError names the
        argument, and the first bad index of an array); ``max_aniso`` is 1
        to 1024, ``min_lod`` 0 to ``max_lod``.
        """
        threads = _threads(threads)
        cols = [
            np.asarray(x, dtype=np.float32) for x in (u, v, dudx, dvdx, dudy, dvdy)
        ]
        shape = np.broadcast_shapes(*(c.shape for c in cols))
        n = math.prod(shape)
        if n == 0:
            return np.zeros(shape + (4,), dtype=np.float32)
        flat = []
        for c in cols:
            if c.size == 1:
                flat.append(c.reshape(1))
            elif c.shape == shape:
                flat.append(np.ascontiguousarray(c).reshape(-1))
            else:
                flat.append(np.ascontiguousarray(np.broadcast_to(c, shape)).reshape(-1))
        wu, wv = _wraps(wrap, wrap_u, wrap_v)
        b = tuple(float(x) for x in border)
        if len(b) != 4:
            raise ValueError(f"border: expected 4 numbers (RGBA), got {len(b)}")
        out = self._native.sample(
            flat[0], flat[1], flat[2], flat[3], flat[4], flat[5], filter, wu, wv,
            float(max_aniso), float(lod_bias), float(min_lod), float(max_lod),
            (b[0], b[1], b[2], b[3]), threads,
        )
        return out.reshape(shape + (4,))

    def _repr_png_(self) -> bytes:
        a = self.to_array(0)
        if self.color_space == "srgb" and a.dtype == np.float32:
            a = np.clip(a, 0.0, 1.0) * 255.0 + 0.5
            a = a.astype(np.uint8)
        return bytes(_parvo.png_bytes(a))

    # Immutable: a copy is the object itself (pickling rebuilds it).
    def __copy__(self) -> "Texture":
        return self

    def __deepcopy__(self, memo: Any) -> "Texture":
        return self

    def __repr__(self) -> str:
        return "parvo." + repr(self._native)
