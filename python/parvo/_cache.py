"""The texture cache: :class:`TextureCache`, the memory cap that tiled,
mip-mapped texture files (``parvo maketx``) are read through, tile by tile."""

from __future__ import annotations

from typing import Any, Dict

from . import _parvo


class TextureCache:
    """A texture cache holding at most ``max_mib`` MiB of decoded tiles.

    Tiled, mip-mapped OpenEXR files opened with ``Texture.open(path,
    cache=...)`` are read lazily, tile by tile, through it; textures opened
    through one cache share its cap. :meth:`TextureCache.global_cache` is the
    process's cache, which scenes, models and ``Texture.open`` without
    ``cache`` use (``parvo render --texture-cache-mib`` sets its cap).
    Lookups give the same values for any cap.
    """

    __slots__ = ("_native",)

    def __init__(self, max_mib: float = 1024.0) -> None:
        self._native = _parvo.TextureCache(float(max_mib))

    @classmethod
    def global_cache(cls) -> "TextureCache":
        """The process's cache (1024 MiB unless changed)."""
        c = cls.__new__(cls)
        c._native = _parvo.TextureCache.global_cache()
        return c

    @property
    def max_mib(self) -> float:
        """The memory cap in MiB (settable; a lower cap evicts on the next load)."""
        return self._native.max_mib

    @max_mib.setter
    def max_mib(self, value: float) -> None:
        self._native.max_mib = float(value)

    def stats(self) -> Dict[str, Any]:
        """Hits, misses, tiles and bytes read, evictions, resident and peak
        resident bytes, and the same per file (``files``: a list of dicts
        with ``path``)."""
        return dict(self._native.stats())

    def reset_stats(self) -> None:
        """Sets the counters back to zero (resident tiles stay)."""
        self._native.reset_stats()

    def __repr__(self) -> str:
        return "parvo." + repr(self._native)
