"""Argument normalisation shared by the package's modules: counts, the
fields that are set, wrap modes, and texel arrays of a stored sample type."""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
Vec = Union[Sequence[float], np.ndarray]

_U32_MAX = 2**32 - 1


def _u32(name: str, v: Optional[int]) -> Optional[int]:
    """``v`` as an unsigned 32-bit count, or a ValueError naming ``name``."""
    if v is None:
        return None
    try:
        n = int(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected an integer, got {v!r}") from None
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


def _texels(array: Any, what: str = "array") -> np.ndarray:
    """An array of a sample type the library stores (uint8, uint16,
    float32; float64 and float16 become float32)."""
    a = np.asarray(array)
    if a.dtype in (np.uint8, np.uint16, np.float32):
        return a
    if a.dtype.kind == "f":
        return a.astype(np.float32)
    raise ValueError(
        f"{what}: dtype {a.dtype} is not supported: expected uint8, uint16, "
        "float32 or float64 (convert 8-bit integers with .astype(np.uint8))"
    )
