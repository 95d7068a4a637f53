"""Image files and arrays: reading, writing, and :class:`Image`, an array
that shows itself in Jupyter."""

from __future__ import annotations

import os
from typing import Any, Optional, Tuple

import numpy as np

from . import _parvo
from ._common import PathLike, _pil_array, _texels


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


def to_srgb8(linear: Any) -> np.ndarray:
    """Linear float samples (any shape) to 8-bit sRGB codes with the
    library's exact encoder: the bytes a PNG written by the CLI (or
    :func:`save_image`) holds for a float image. uint8 arrays are returned
    as they are. For an (H, W, 2) or (H, W, 4) array the last channel is
    alpha and is stored linearly, as PNG output does."""
    pil = _pil_array(linear)
    a = pil if pil is not None else np.asarray(linear)
    if a.dtype == np.uint8:
        return a
    if a.dtype.kind not in "fiu":
        raise ValueError(f"to_srgb8: expected a float array, got dtype {a.dtype}")
    if a.dtype.kind in "iu":
        raise ValueError(
            f"to_srgb8: dtype {a.dtype} holds codes, not linear values: convert with "
            ".astype(np.float32) / max first"
        )
    alpha = a.ndim == 3 and a.shape[-1] in (2, 4)
    result: np.ndarray = _parvo.to_srgb8(np.ascontiguousarray(a, dtype=np.float32), alpha)
    return result


def to_pil(array: Any) -> Any:
    """A PIL image of an image array (needs Pillow): float arrays are
    linear colour, encoded exactly to sRGB as the CLI's PNG output
    (:func:`to_srgb8`); uint8 arrays are taken as they are, uint16 as
    16-bit grey or rounded to 8 bits. ``image.save("out.png")`` then writes
    the CLI's bytes."""
    try:
        import PIL.Image
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("to_pil needs Pillow: pip install pillow") from None
    a = np.asarray(array)
    if a.ndim == 3 and a.shape[-1] == 1:
        a = a[..., 0]
    if a.dtype == np.uint16:
        if a.ndim == 2:
            return PIL.Image.fromarray(a)
        a = ((a.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    elif a.dtype != np.uint8:
        a = to_srgb8(a)
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[-1] not in (2, 3, 4)):
        raise ValueError(f"to_pil: expected (H, W) or (H, W, C) with C 1 to 4, got {a.shape}")
    return PIL.Image.fromarray(np.ascontiguousarray(a))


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

    def to_pil(self) -> Any:
        """The image as a PIL image (needs Pillow), see :func:`to_pil`."""
        return to_pil(self.array)

    def save(self, path: PathLike) -> None:
        """Writes the image (.png or .exr), see :func:`save_image`."""
        save_image(self.array, path)

    def __repr__(self) -> str:
        return f"parvo.Image(shape={self.shape}, dtype={self.array.dtype})"
