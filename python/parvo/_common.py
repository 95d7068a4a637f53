"""Argument normalisation shared by the package's modules: counts, the
fields that are set, wrap modes, and texel arrays of a stored sample type."""

from __future__ import annotations

import math
import operator
import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
Vec = Union[Sequence[float], np.ndarray]

_U32_MAX = 2**32 - 1


def _int(name: str, v: Any) -> int:
    """``v`` as an int: ints (and NumPy integers) as they are, floats only
    when whole (``32.0``; ``32.7`` is a ValueError naming ``name``)."""
    if isinstance(v, bool):
        raise TypeError(f"{name}: expected an integer, got {v!r}")
    try:
        return operator.index(v)
    except TypeError:
        pass
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isfinite(f) and f.is_integer():
            return int(f)
        raise ValueError(f"{name} {v!r}: expected a whole number")
    raise TypeError(f"{name}: expected an integer, got {v!r}")


def _finite(name: str, v: Any) -> Optional[float]:
    """``v`` as a float, or a ValueError naming ``name`` if it is NaN or
    infinite (None stays None)."""
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{name} {f}: expected a finite number")
    return f


def _threads(v: Any) -> Optional[int]:
    """A worker count (at least 1), or None for all cores."""
    if v is None:
        return None
    n = _int("threads", v)
    if n < 1:
        raise ValueError(f"threads {n}: must be at least 1")
    return n


def _u32(name: str, v: Optional[int]) -> Optional[int]:
    """``v`` as an unsigned 32-bit count, or a ValueError naming ``name``."""
    if v is None:
        return None
    n = _int(name, v)
    if n < 0 or n > _U32_MAX:
        raise ValueError(f"{name} {n}: expected 1 to {_U32_MAX}")
    return n


def _count(name: str, v: int) -> int:
    """Like :func:`_u32` for a required count."""
    n = _u32(name, v)
    assert n is not None
    return n


def _clean(**fields: Any) -> Dict[str, Any]:
    """The fields that are set (not None)."""
    return {k: v for k, v in fields.items() if v is not None}


def _wraps(wrap: str, wrap_u: Optional[str], wrap_v: Optional[str]) -> Tuple[str, str]:
    return (wrap_u or wrap, wrap_v or wrap)


def _is_array(x: Any) -> bool:
    """Whether ``x`` is array data: a NumPy array, or anything NumPy takes
    as one without copying element by element (``__array__``, the array
    interface or the buffer protocol: PIL images, PyTorch CPU tensors, ...)."""
    return isinstance(x, np.ndarray) or any(
        hasattr(x, a) for a in ("__array__", "__array_interface__", "__array_struct__")
    )


def _pil_array(image: Any) -> Optional[np.ndarray]:
    """The samples of a PIL image as the library stores them (L, LA, RGB,
    RGBA 8-bit; I;16 16-bit; F float32; palette and other modes via RGBA
    or RGB), or None if ``image`` is not a PIL image."""
    mode = getattr(image, "mode", None)
    if not isinstance(mode, str) or not hasattr(image, "convert") or not hasattr(image, "getbands"):
        return None
    if mode in ("L", "LA", "RGB", "RGBA", "F"):
        return np.asarray(image)
    if mode.startswith("I;16"):
        return np.asarray(image).astype(np.uint16)
    if mode in ("1", "P", "PA", "La", "RGBa", "RGBX", "CMYK", "YCbCr", "LAB", "HSV"):
        has_alpha = "A" in image.getbands() or "transparency" in getattr(image, "info", {})
        return np.asarray(image.convert("RGBA" if has_alpha else "RGB"))
    raise ValueError(
        f"PIL image of mode {mode}: expected L, LA, RGB, RGBA, I;16, F or a mode "
        "that converts to RGB(A)"
    )


def _texels(array: Any, what: str = "array") -> np.ndarray:
    """An array of a sample type the library stores (uint8, uint16,
    float32; float64 and float16 become float32). Takes NumPy arrays, PIL
    images and anything with ``__array__``."""
    pil = _pil_array(array)
    a = pil if pil is not None else np.asarray(array)
    if a.dtype in (np.uint8, np.uint16, np.float32, np.float64):
        # float64 is converted by the native side, which names a value
        # beyond float32's range.
        return a
    if a.dtype.kind == "f":
        return a.astype(np.float32)
    raise ValueError(
        f"{what}: dtype {a.dtype} is not supported: expected uint8, uint16, "
        "float32 or float64 (convert 8-bit integers with .astype(np.uint8))"
    )
