"""Scenes built in code: :class:`Scene`, a scene document in the
vocabulary of the scene format that goes through the library's loader, and
:func:`layer`, a material's texture layer."""

from __future__ import annotations

import copy
import os
import warnings
from typing import Any, Dict, Iterable, List, Optional, Tuple, Union

import numpy as np

from . import _parvo
from ._common import PathLike, Vec, _clean, _count, _is_array, _pil_array, _u32
from ._mesh import Mesh
from ._names import TEXTURE_MODES
from ._texture import Texture

#: A resolved scene, ready to render (see :meth:`Scene.resolve`).
ResolvedScene = _parvo.ResolvedScene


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


#: The files that :meth:`Scene.load` and :func:`~parvo.render` stage as models.
_MODEL_EXTENSIONS = (".obj", ".gltf", ".glb")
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
        background: Optional[Union[Vec, str]] = None,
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
        self._resolved: Optional[ResolvedScene] = None
        self.set_image(
            width=width, height=height, spp=spp, background=background, encoding=encoding
        )
        self.set_options(shading=shading, ambient=ambient, cull_backfaces=cull_backfaces)

    # -- pickling -------------------------------------------------------------

    def __getstate__(self) -> Dict[str, Any]:
        # The document, the array textures and meshes (they pickle their
        # arrays); the resolved scene is made again on the first render.
        state = dict(self.__dict__)
        state["_resolved"] = None
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __copy__(self) -> "Scene":
        # The document is copied (editing the copy leaves this scene as it
        # is); textures, meshes and the resolved scene are immutable and shared.
        c = Scene.__new__(Scene)
        c.__dict__.update(self.__dict__)
        c._doc = copy.deepcopy(self._doc)
        c._textures = dict(self._textures)
        c._meshes = dict(self._meshes)
        return c

    def __deepcopy__(self, memo: Dict[int, Any]) -> "Scene":
        return self.__copy__()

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
        s = cls._loaded(text, p, os.path.dirname(p) or ".", resolved)
        s._file = p
        return s

    @classmethod
    def from_toml(
        cls, text: str, *, base_dir: Optional[PathLike] = None, name: str = "<string>"
    ) -> "Scene":
        """A scene from scene-file text; relative paths are relative to
        ``base_dir`` (default: the current folder); ``name`` names it in errors."""
        base = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        resolved = _warn(_parvo.scene_from_toml(text, name, base))
        return cls._loaded(text, name, base, resolved)

    @classmethod
    def _loaded(cls, text: str, name: str, base_dir: str, resolved: Any) -> "Scene":
        """The editable scene of scene-file ``text`` that the loader has
        resolved to ``resolved``."""
        s = cls(name=name, base_dir=base_dir)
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

    def _append(self, key: str, entry: Dict[str, Any]) -> int:
        """Appends ``entry`` to the array of tables ``key``; returns its index."""
        entries: List[Dict[str, Any]] = self._doc.setdefault(key, [])
        entries.append(entry)
        self._changed()
        return len(entries) - 1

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
        background: Optional[Union[Vec, str]] = None,
        encoding: Optional[str] = None,
    ) -> "Scene":
        """The ``[image]`` table: size, samples per pixel, background
        (linear RGB, or ``"transparent"``: the render then has a fourth
        channel, alpha = coverage, and colour straight in uint8, premultiplied
        in float32), 8-bit ``encoding`` (``"srgb"`` or ``"linear"``)."""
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
        texture_cache_mib: Optional[int] = None,
    ) -> "Scene":
        """``shading`` (``"flat"``, ``"gouraud"``, ``"gouraud-separate"``,
        ``"phong"``), the global ambient ``a_glob``, back-face culling, and
        the texture cache's cap in MiB that the scene asks for
        (``[texture_cache] max_mib``: set on the process's cache,
        ``TextureCache.global_cache()``, when the scene is resolved)."""
        if texture_cache_mib is not None:
            self._merge("texture_cache", {"max_mib": int(texture_cache_mib)})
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
        if _is_array(source) or _pil_array(source) is not None:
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
        ``alpha_mode``, ``alpha_cutoff``, ``double_sided``, ``cull_backfaces``, ``unlit``,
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
        entry = _clean(**fields)
        if material is not None:
            entry = {"material": material, **entry}
        return self._append("objects", entry)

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
        return self._append("lights", {"type": type, **_clean(**fields)})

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

    def resolve(self) -> ResolvedScene:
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

    def render(
        self,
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
        """``parvo.render(self, ...)``, see :func:`parvo.render`."""
        # Imported here: parvo.render takes Scenes, so its module imports this one.
        from ._render import render

        return render(
            self, width, height, spp, threads, srgb8,
            filter=filter, max_aniso=max_aniso, debug=debug,
        )

    def __repr__(self) -> str:
        d = self._doc
        return (
            f"parvo.Scene({self._name!r}: {len(d.get('textures', {}))} textures, "
            f"{len(d.get('materials', {}))} materials, {len(d.get('objects', []))} objects, "
            f"{len(d.get('lights', []))} lights)"
        )
