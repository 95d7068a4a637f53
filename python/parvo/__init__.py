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

import math
import os
import warnings
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _parvo

__all__ = [
    "DEBUG_VIEWS",
    "FILTERS",
    "Image",
    "Mesh",
    "PROCEDURAL_KINDS",
    "ResolvedScene",
    "Scene",
    "TEXTURE_MODES",
    "Texture",
    "WRAPS",
    "layer",
    "procedural",
    "read_image",
    "render",
    "save_image",
]

__version__: str = _parvo.__version__

#: Texture layer modes (what a layer drives), as in scene files.
TEXTURE_MODES: Tuple[str, ...] = tuple(_parvo.TEXTURE_MODES)
#: Texture filters, cheapest first.
FILTERS: Tuple[str, ...] = tuple(_parvo.FILTERS)
#: Wrap modes.
WRAPS: Tuple[str, ...] = tuple(_parvo.WRAPS)
#: Procedural texture kinds.
PROCEDURAL_KINDS: Tuple[str, ...] = tuple(_parvo.PROCEDURAL_KINDS)
#: False-colour views of the texture pipeline (``render(..., debug=...)``).
DEBUG_VIEWS: Tuple[str, ...] = tuple(_parvo.DEBUG_VIEWS)

#: A resolved scene, ready to render (see :meth:`Scene.resolve`).
ResolvedScene = _parvo.ResolvedScene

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


# ---------------------------------------------------------------------------
# Images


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


# ---------------------------------------------------------------------------
# Textures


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
        (grey + alpha), 3 (RGB) or 4 (RGBA); row 0 is v = 0.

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
    ) -> "Texture":
        """A texture from a PNG, JPEG, OpenEXR or HDR file (8/16-bit files
        are sRGB, float files linear, unless ``color_space`` says)."""
        wu, wv = _wraps(wrap, wrap_u, wrap_v)
        return cls(
            _parvo.Texture.open(
                os.fspath(path), color_space, kernel, wu, wv, alpha_coverage
            )
        )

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
    ) -> np.ndarray:
        """Samples the texture at texture coordinates (u, v) with their
        screen derivatives (the pixel footprint), vectorised.

        The six arguments are scalars or arrays that broadcast together; the
        result has their shape plus a last axis of 4: linear RGBA with
        premultiplied alpha, float32. Coordinates are normalised (the
        texture spans [0, 1]²; texel (i, j) has its centre at
        ((i + ½)/w, (j + ½)/h)); derivatives are in the same units. Runs
        the library's batch sampler with the GIL released.
        """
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
            (b[0], b[1], b[2], b[3]),
        )
        return out.reshape(shape + (4,))

    def _repr_png_(self) -> bytes:
        a = self.to_array(0)
        if self.color_space == "srgb" and a.dtype == np.float32:
            a = np.clip(a, 0.0, 1.0) * 255.0 + 0.5
            a = a.astype(np.uint8)
        return bytes(_parvo.png_bytes(a))

    def __repr__(self) -> str:
        return "parvo." + repr(self._native)


def procedural(kind: str, size: int = 512, *, srgb8: bool = False, **params: Any) -> np.ndarray:
    """Bakes a procedural texture over uv [0, 1]² into a ``size`` x ``size``
    image, as ``parvo texture KIND --size N`` does: each texel evaluated at
    its centre over its own footprint. ``params`` are the kind's fields
    (see docs/procedural.md), e.g. ``procedural("noise", 256, octaves=6,
    seed=3, tileable=True)``. Returns (N, N, 3): float32 linear, or uint8
    sRGB (the CLI's bytes) with ``srgb8=True``. Solid kinds are baked as
    their z = 0 slice, with a warning."""
    n = _count("procedural: size", size)
    array, solid = _parvo.procedural(kind, n, params, srgb8)
    if solid:
        warnings.warn(f"`{kind}` is a solid texture: baking its z = 0 slice", stacklevel=2)
    return array


# ---------------------------------------------------------------------------
# Meshes and scenes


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

    def __repr__(self) -> str:
        return f"parvo.Mesh({self.vertex_count} vertices, {self.triangle_count} triangles)"


def layer(texture: Union[str, Texture], mode: str = "diffuse", **fields: Any) -> Dict[str, Any]:
    """A material layer: ``texture`` (a texture name, or a :class:`Texture`
    that the scene adds for you) driving ``mode`` (one of
    :data:`TEXTURE_MODES`), with the scene format's layer fields (``scale``,
    ``offset``, ``rotation``, ``filter``, ``wrap``, ``factor``,
    ``channel``, ``green``, ``midlevel``)."""
    if mode not in TEXTURE_MODES:
        raise ValueError(f"mode `{mode}`: expected one of {', '.join(TEXTURE_MODES)}")
    return {"texture": texture, "mode": mode, **fields}


def _warn(resolved: Any) -> Any:
    """Issues the loader's warnings of a resolved scene as Python warnings."""
    for w in resolved.warnings:
        warnings.warn(w, stacklevel=3)
    return resolved


_PLACEHOLDER_PATTERN = {"kind": "checker", "size": 1, "cells": 1}
_TEXTURE_SAMPLER_FIELDS = ("filter", "wrap", "wrap_u", "wrap_v", "max_aniso", "lod_bias")


class Scene:
    """A scene built in code, in the vocabulary of the scene format
    (docs/scene-format.md): every keyword is the field of the same name,
    and the scene goes through the same loader as scene files, with the
    same checks and messages. Textures and meshes may come from NumPy
    arrays.

        s = parvo.Scene(320, 240)
        s.set_camera(eye=[0, 1, 4], target=[0, 0, 0])
        s.add_texture("noise", procedural={"kind": "noise", "octaves": 5})
        s.add_material("m", diffuse=[1, 1, 1], layers=[parvo.layer("noise")])
        s.add_sphere("m", radius=1)
        s.add_point_light([2, 3, 4])
        img = parvo.render(s)

    ``Scene.load(path)`` reads a scene file (and can then be edited).
    """

    def __init__(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        spp: Optional[int] = None,
        background: Optional[Vec] = None,
        encoding: Optional[str] = None,
        shading: Optional[str] = None,
        ambient: Optional[Vec] = None,
        cull_backfaces: Optional[bool] = None,
        name: str = "<parvo.Scene>",
        base_dir: Optional[PathLike] = None,
    ) -> None:
        self._doc: Dict[str, Any] = {}
        self._textures: Dict[str, Texture] = {}
        self._meshes: Dict[int, Tuple[str, str, Mesh]] = {}
        self._name = name
        self._base_dir = os.fspath(base_dir) if base_dir is not None else None
        self._file: Optional[str] = None
        self._resolved: Optional[Any] = None
        self.set_image(
            width=width, height=height, spp=spp, background=background, encoding=encoding
        )
        self.set_options(shading=shading, ambient=ambient, cull_backfaces=cull_backfaces)

    # -- loading --------------------------------------------------------------

    @classmethod
    def load(cls, path: PathLike) -> "Scene":
        """Loads a scene file as ``parvo render`` does (same errors). The
        scene can then be edited; relative paths stay relative to its folder.
        A model file (.obj, .gltf, .glb) gives :meth:`Scene.from_model`."""
        p = os.fspath(path)
        if p.lower().endswith(_MODEL_EXTENSIONS):
            return cls.from_model(p)
        resolved = _warn(_parvo.load_scene(p))
        with open(p, encoding="utf-8") as f:
            text = f.read()
        s = cls(name=p, base_dir=os.path.dirname(p) or ".")
        s._doc = _parvo.parse_toml(text, p)
        s._file = p
        s._resolved = resolved
        return s

    @classmethod
    def from_toml(
        cls, text: str, *, base_dir: Optional[PathLike] = None, name: str = "<string>"
    ) -> "Scene":
        """A scene from scene-file text; relative paths are relative to
        ``base_dir`` (default: the current folder); ``name`` names it in errors."""
        base = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        resolved = _warn(_parvo.scene_from_toml(text, name, base))
        s = cls(name=name, base_dir=base)
        s._doc = _parvo.parse_toml(text, name)
        s._resolved = resolved
        return s

    @classmethod
    def from_model(
        cls,
        path: PathLike,
        view: str = "iso",
        width: int = 640,
        height: int = 480,
        *,
        spp: int = 1,
    ) -> "Scene":
        """A model file (OBJ/MTL, glTF, GLB) on stage, as ``parvo render
        MODEL`` shows it: the camera framed on its bounding box from
        ``view`` (``"front"``, ``"side"``, ``"top"``, ``"iso"``,
        ``"AZIMUTH,ELEVATION"`` in degrees, or ``"camera"``: the file's first
        camera) and a three-light rig that follows the camera. The result
        is an ordinary scene (the model is a ``file`` object) that can be
        edited; the loader's warnings (a missing texture, ...) are Python
        warnings."""
        p = os.fspath(path)
        doc, _warnings = _parvo.stage_model(
            p, view, _count("width", width), _count("height", height), _count("spp", spp)
        )
        s = cls(name=p)
        s._doc = doc
        s._doc["objects"] = [{"file": os.path.abspath(p)}]
        return s

    # -- settings -------------------------------------------------------------

    def _changed(self) -> None:
        self._resolved = None
        self._file = None

    def _merge(self, key: str, fields: Dict[str, Any]) -> "Scene":
        fields = _clean(**fields)
        if fields:
            self._doc.setdefault(key, {}).update(fields)
            self._changed()
        return self

    def set_image(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        spp: Optional[int] = None,
        background: Optional[Vec] = None,
        encoding: Optional[str] = None,
    ) -> "Scene":
        """The ``[image]`` table: size, samples per pixel, background
        (linear RGB), 8-bit ``encoding`` (``"srgb"`` or ``"linear"``)."""
        return self._merge(
            "image",
            dict(
                width=_u32("width", width),
                height=_u32("height", height),
                spp=_u32("spp", spp),
                background=background,
                encoding=encoding,
            ),
        )

    def set_camera(
        self,
        eye: Optional[Vec] = None,
        target: Optional[Vec] = None,
        up: Optional[Vec] = None,
        *,
        fov_y: Optional[float] = None,
        near: Optional[float] = None,
        far: Optional[float] = None,
    ) -> "Scene":
        """The ``[camera]``: gluLookAt(eye, target, up), gluPerspective(fov_y, W/H, near, far)."""
        return self._merge(
            "camera", dict(eye=eye, target=target, up=up, fov_y=fov_y, near=near, far=far)
        )

    def set_options(
        self,
        *,
        shading: Optional[str] = None,
        ambient: Optional[Vec] = None,
        cull_backfaces: Optional[bool] = None,
    ) -> "Scene":
        """``shading`` (``"flat"``, ``"gouraud"``, ``"gouraud-separate"``,
        ``"phong"``), the global ambient ``a_glob``, back-face culling."""
        if shading is not None:
            self._doc["shading"] = shading
            self._changed()
        if cull_backfaces is not None:
            self._doc["cull_backfaces"] = bool(cull_backfaces)
            self._changed()
        if ambient is not None:
            self._merge("ambient", {"a_glob": ambient})
        return self

    # -- textures and materials -----------------------------------------------

    def add_texture(self, name: str, source: Any = None, **fields: Any) -> str:
        """Adds texture ``name``: ``source`` is a :class:`Texture`, an image
        array, or an image file path; or give the scene format's
        ``file=``, ``pattern={...}`` or ``procedural={...}``. Other fields:
        ``filter``, ``wrap``, ``wrap_u``, ``wrap_v``, ``max_aniso``,
        ``lod_bias``, ``color_space`` (files). Returns the name."""
        if not isinstance(name, str) or not name:
            raise ValueError("a texture needs a non-empty name")
        if isinstance(source, np.ndarray):
            source = Texture.from_array(source)
        self._textures.pop(name, None)
        entry = _clean(**fields)
        if isinstance(source, Texture):
            extra = [k for k in entry if k not in _TEXTURE_SAMPLER_FIELDS]
            if extra:
                raise ValueError(
                    f"textures.{name}: a texture made from an array takes only "
                    f"{', '.join(_TEXTURE_SAMPLER_FIELDS)}, not {', '.join(extra)}"
                )
            entry["pattern"] = dict(_PLACEHOLDER_PATTERN)
            self._textures[name] = source
        elif source is not None:
            entry["file"] = self._file_path(source)
        self._doc.setdefault("textures", {})[name] = entry
        self._changed()
        return name

    def _file_path(self, path: PathLike) -> str:
        """A file path as the loader will resolve it: relative to the
        scene's folder, or (for scenes built in code) to the current folder
        at the time it was added."""
        p = os.fspath(path)
        return p if self._base_dir is not None else os.path.abspath(p)

    def _texture_name(self, t: Any) -> Any:
        if isinstance(t, Texture):
            for known, v in self._textures.items():
                if v is t:
                    return known
            k = len(self._doc.get("textures", {}))
            name = f"texture{k}"
            while name in self._doc.get("textures", {}):
                k += 1
                name = f"texture{k}"
            return self.add_texture(name, t)
        return t

    def add_material(
        self, name: str, *, layers: Iterable[Dict[str, Any]] = (), **fields: Any
    ) -> str:
        """Adds material ``name`` of the extended Blinn-Phong model:
        ``diffuse``/``m_diff``, ``ambient``/``m_amb``, ``specular``/``m_spec``,
        ``shininess``/``m_shi``, ``emission``/``m_emi``, ``opacity``,
        ``alpha_mode``, ``alpha_cutoff``, ``double_sided``, ``unlit``,
        ``tessellation``, and ``layers`` (see :func:`layer`). Returns the name."""
        if not isinstance(name, str) or not name:
            raise ValueError("a material needs a non-empty name")
        entry = _clean(**fields)
        ls = []
        for l in layers:
            l = dict(l)
            if "texture" in l:
                l["texture"] = self._texture_name(l["texture"])
            ls.append(l)
        if ls:
            entry["layers"] = ls
        self._doc.setdefault("materials", {})[name] = entry
        self._changed()
        return name

    # -- objects --------------------------------------------------------------

    def add_object(self, material: Optional[str], **fields: Any) -> int:
        """Adds an object with ``material`` and the scene format's fields:
        one shape (``plane``, ``box``, ``sphere``, ``cylinder``, ``torus``,
        ``mesh`` as dicts, or ``file``) and ``name``, ``translate``,
        ``rotate``, ``scale``. Returns the object's index."""
        objects = self._doc.setdefault("objects", [])
        entry = _clean(**fields)
        if material is not None:
            entry = {"material": material, **entry}
        objects.append(entry)
        self._changed()
        return len(objects) - 1

    def add_plane(
        self, material: str, size: Optional[Vec] = None, uv_repeat: Optional[Vec] = None,
        **placement: Any,
    ) -> int:
        """A plane at y = 0 (normal +y), ``size`` along x and z."""
        return self.add_object(material, plane=_clean(size=size, uv_repeat=uv_repeat), **placement)

    def add_box(self, material: str, size: Optional[Vec] = None, **placement: Any) -> int:
        """An axis-aligned box centred at the origin."""
        return self.add_object(material, box=_clean(size=size), **placement)

    def add_sphere(
        self, material: str, radius: Optional[float] = None, center: Optional[Vec] = None,
        *, slices: Optional[int] = None, stacks: Optional[int] = None, **placement: Any,
    ) -> int:
        """A UV sphere."""
        return self.add_object(
            material,
            sphere=_clean(radius=radius, center=center, slices=slices, stacks=stacks),
            **placement,
        )

    def add_cylinder(
        self, material: str, radius: Optional[float] = None, height: Optional[float] = None,
        *, slices: Optional[int] = None, caps: Optional[bool] = None, **placement: Any,
    ) -> int:
        """A cylinder around y, centred."""
        return self.add_object(
            material,
            cylinder=_clean(radius=radius, height=height, slices=slices, caps=caps),
            **placement,
        )

    def add_torus(
        self, material: str, major_radius: Optional[float] = None,
        minor_radius: Optional[float] = None, *, slices: Optional[int] = None,
        sides: Optional[int] = None, **placement: Any,
    ) -> int:
        """A torus around y."""
        return self.add_object(
            material,
            torus=_clean(
                major_radius=major_radius, minor_radius=minor_radius, slices=slices, sides=sides
            ),
            **placement,
        )

    def add_mesh(
        self, material: str, mesh: Any, indices: Any = None, normals: Any = None,
        uvs: Any = None, **placement: Any,
    ) -> int:
        """A mesh: a :class:`Mesh`, or its arrays (positions, indices,
        normals, uvs). ``placement``: ``name``, ``translate``, ``rotate``, ``scale``."""
        if not isinstance(mesh, Mesh):
            if indices is None:
                raise ValueError("add_mesh: give a Mesh, or positions and indices")
            mesh = Mesh(mesh, indices, normals, uvs)
        k = len(self._doc.get("objects", []))
        name = placement.pop("name", None) or f"objects[{k}]"
        # A placeholder that the native side finds by its tag and replaces.
        tag = f"\x00parvo array mesh {k}"
        self.add_object(material, mesh={"positions": [[0.0, 0.0, 0.0]]}, name=tag, **placement)
        self._meshes[k] = (tag, name, mesh)
        return k

    def add_model(self, path: PathLike, material: Optional[str] = None, **placement: Any) -> int:
        """An asset file (OBJ/MTL, glTF, GLB) as an object, with its own
        materials (``material`` overrides them), where the library supports it."""
        return self.add_object(material, file=self._file_path(path), **placement)

    # -- lights ---------------------------------------------------------------

    def add_light(self, type: str = "point", **fields: Any) -> int:
        """Adds a light with the scene format's fields (``position``,
        ``direction``, ``spot_direction``, ``cutoff``, ``exponent``,
        ``s_amb``, ``s_diff``, ``s_spec``, ``kc``, ``kl``, ``kq``,
        ``projector``). Returns its index."""
        lights = self._doc.setdefault("lights", [])
        lights.append({"type": type, **_clean(**fields)})
        self._changed()
        return len(lights) - 1

    def add_point_light(self, position: Vec, **fields: Any) -> int:
        """A point light at ``position``."""
        return self.add_light("point", position=position, **fields)

    def add_directional_light(self, direction: Vec, **fields: Any) -> int:
        """A light at infinity; ``direction`` points towards the light."""
        return self.add_light("directional", direction=direction, **fields)

    def add_spot_light(
        self, position: Vec, spot_direction: Vec, cutoff: Optional[float] = None,
        exponent: Optional[float] = None, **fields: Any,
    ) -> int:
        """A spot light: cone axis ``spot_direction``, half-angle ``cutoff`` (degrees)."""
        return self.add_light(
            "spot", position=position, spot_direction=spot_direction,
            cutoff=cutoff, exponent=exponent, **fields,
        )

    # -- results --------------------------------------------------------------

    def to_dict(self) -> Dict[str, Any]:
        """The scene document (the scene format as nested dicts). Textures
        and meshes from arrays appear as placeholders."""
        return self._doc

    def to_toml(self) -> str:
        """The scene as scene-file text (array textures and meshes appear as placeholders)."""
        return _parvo.to_toml_text(self._doc)

    def resolve(self) -> Any:
        """The resolved scene (decoded textures, world-space meshes), made
        once and kept until the scene changes. Raises the loader's errors."""
        if self._resolved is None:
            if self._file is not None:
                self._resolved = _parvo.load_scene(self._file)
            else:
                base = self._base_dir if self._base_dir is not None else os.getcwd()
                self._resolved = _parvo.scene_from_doc(
                    self._doc,
                    self._name,
                    base,
                    [(k, t._native) for k, t in self._textures.items()],
                    [(k, tag, name, m._native) for k, (tag, name, m) in self._meshes.items()],
                )
            _warn(self._resolved)
        return self._resolved

    @property
    def triangle_count(self) -> int:
        """Triangles over all objects."""
        return int(self.resolve().triangle_count)

    def render(self, **options: Any) -> np.ndarray:
        """``parvo.render(self, **options)``."""
        return render(self, **options)

    def __repr__(self) -> str:
        d = self._doc
        return (
            f"parvo.Scene({self._name!r}: {len(d.get('textures', {}))} textures, "
            f"{len(d.get('materials', {}))} materials, {len(d.get('objects', []))} objects, "
            f"{len(d.get('lights', []))} lights)"
        )


_MODEL_EXTENSIONS = (".obj", ".gltf", ".glb")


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
    (unclamped, as EXR output), or with ``srgb8=True`` uint8 encoded as the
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

