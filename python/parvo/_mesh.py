"""Triangle meshes from arrays: :class:`Mesh`."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _parvo
from ._common import _U32_MAX


class Mesh:
    """A triangle mesh from arrays, in object space.

    ``positions``: (n, 3); ``indices``: (m, 3) integers (or a flat list of
    3m), counter-clockwise seen from the front; ``normals``: (n, 3) or None
    (area-weighted from the faces); ``uvs``: (n, 2) or None (all zero).
    """

    __slots__ = ("_native",)

    def __init__(
        self,
        positions: Any,
        indices: Any,
        normals: Any = None,
        uvs: Any = None,
    ) -> None:
        def rows(name: str, a: Any, k: int) -> np.ndarray:
            r: np.ndarray = np.ascontiguousarray(a, dtype=np.float64)
            if r.ndim != 2 or r.shape[1] != k:
                raise ValueError(f"{name}: expected shape (n, {k}), got {r.shape}")
            return r

        p = rows("positions", positions, 3)
        i = np.asarray(indices)
        if i.size == 0:
            i = np.zeros((0, 3), dtype=np.uint32)
        if i.dtype.kind not in "iu":
            raise ValueError(f"indices: expected integers, got dtype {i.dtype}")
        if i.ndim == 1 and i.size % 3 == 0:
            i = i.reshape(-1, 3)
        if i.ndim != 2 or i.shape[1] != 3:
            raise ValueError(f"indices: expected shape (m, 3), got {i.shape}")
        if i.size and (int(i.min()) < 0 or int(i.max()) > _U32_MAX):
            raise ValueError(
                f"indices: {int(i.min())} to {int(i.max())}, expected 0 to {len(p) - 1}"
            )
        i = np.ascontiguousarray(i, dtype=np.uint32)
        n = None if normals is None else rows("normals", normals, 3)
        t = None if uvs is None else rows("uvs", uvs, 2)
        self._native = _parvo.Mesh(p, i, n, t)

    @property
    def vertex_count(self) -> int:
        """Number of vertices."""
        return self._native.vertex_count

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return self._native.triangle_count

    # Immutable: a copy is the object itself (pickling rebuilds it).
    def __copy__(self) -> "Mesh":
        return self

    def __deepcopy__(self, memo: Any) -> "Mesh":
        return self

    def __repr__(self) -> str:
        return f"parvo.Mesh({self.vertex_count} vertices, {self.triangle_count} triangles)"
