"""Image files and arrays: reading, writing, and :class:`Image`, an array
that shows itself in Jupyter."""

from __future__ import annotations

import os
from typing import Any, Optional, Tuple

import numpy as np

from . import _parvo
from ._common import PathLike, _texels


def read_image(path: PathLike, color_space: Optional[str] = None) -> np.ndarray:
    """Decodes a PNG, JPEG, OpenEXR or Radiance HDR file to an (H, W, C)
    array of the file's sample type (uint8, uint16 or float32), as stored:
    8/16-bit samples are sRGB codes unless the file is data."""
    array, _space = _parvo.read_image(os.fspath(path), color_space)
    return array


def save_image(array: Any, path: PathLike, color_space: Optional[str] = None) -> None:
    """Writes an (H, W) or (H, W, C) array to ``path`` (.png or .exr), as the
    CLI writes its images: atomically, float arrays taken as linear colour
    (sRGB-encoded exactly in PNG), 8/16-bit arrays written as they are."""
    _parvo.save_image(_texels(array), os.fspath(path), color_space)


class Image:
    """An image array that shows itself in Jupyter (``_repr_png_``).

    Float arrays are linear colour and are shown sRGB-encoded; uint8 arrays
    are shown as they are. ``np.asarray(image)`` gives the array back.
    """

    __slots__ = ("array",)

    def __init__(self, array: Any) -> None:
        self.array: np.ndarray = np.asarray(array)

    @property
    def shape(self) -> Tuple[int, ...]:
        """The array's shape."""
        return tuple(self.array.shape)

    def _repr_png_(self) -> bytes:
        return bytes(_parvo.png_bytes(_texels(self.array)))

    def __array__(self, dtype: Any = None, copy: Optional[bool] = None) -> np.ndarray:
        if dtype is not None and np.dtype(dtype) != self.array.dtype:
            return self.array.astype(dtype)
        return self.array.copy() if copy else self.array

    def save(self, path: PathLike) -> None:
        """Writes the image (.png or .exr), see :func:`save_image`."""
        save_image(self.array, path)

    def __repr__(self) -> str:
        return f"parvo.Image(shape={self.shape}, dtype={self.array.dtype})"
