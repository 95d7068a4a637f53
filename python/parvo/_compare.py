"""Comparing two images in a notebook: :func:`compare`, the metrics of
``parvo compare`` (PSNR, SSIM) and a side-by-side picture."""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence

import numpy as np

from . import _parvo
from ._common import _texels
from ._image import Image, to_srgb8


class Comparison:
    """The result of :func:`compare`: the metrics of ``parvo compare`` and
    ``image``, ``a | b | error heat map`` side by side (uint8 sRGB, shown
    by Jupyter).

    ``psnr`` is the PSNR of the sRGB codes in dB (``inf`` for identical
    images), ``psnr_linear`` that of the linear values, ``ssim`` the mean
    SSIM (11x11 Gaussian window; None if the images are smaller than the
    window), ``max_error`` the largest difference in 8-bit codes,
    ``differing`` the number of pixels that differ, ``heatmap`` the
    (H, W, 3) error map (full scale: ``heat_scale`` codes).
    """

    __slots__ = (
        "psnr", "psnr_linear", "mse", "mse_linear", "ssim", "max_error", "pixels",
        "differing", "heatmap", "heat_scale", "image", "labels",
    )

    def __init__(self, metrics: Dict[str, Any], image: np.ndarray, labels: Sequence[str]) -> None:
        self.psnr: float = metrics["psnr_srgb"]
        self.psnr_linear: float = metrics["psnr_linear"]
        self.mse: float = metrics["mse_srgb"]
        self.mse_linear: float = metrics["mse_linear"]
        self.ssim: Optional[float] = metrics["ssim"]
        self.max_error: int = metrics["max_error"]
        self.pixels: int = metrics["pixels"]
        self.differing: int = metrics["differing"]
        self.heatmap: np.ndarray = metrics["heatmap"]
        self.heat_scale: float = metrics["heat_scale"]
        self.image: Image = Image(image)
        self.labels = tuple(labels)

    def _repr_png_(self) -> bytes:
        return self.image._repr_png_()

    def __repr__(self) -> str:
        ssim = "n/a" if self.ssim is None else f"{self.ssim:.4f}"
        a, b = self.labels
        return (
            f"parvo.Comparison({a} vs {b}: PSNR {self.psnr:.2f} dB, SSIM {ssim}, "
            f"max error {self.max_error}, {self.differing} of {self.pixels} pixels differ)"
        )


def _rgb8(a: np.ndarray) -> np.ndarray:
    """An image array as (H, W, 3) sRGB bytes for the picture."""
    if a.ndim == 2:
        a = a[..., None]
    if a.dtype == np.uint16:
        a = ((a.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    elif a.dtype != np.uint8:
        a = to_srgb8(a[..., : 3 if a.shape[-1] >= 3 else 1])
    c = a.shape[-1]
    if c in (1, 2):
        a = np.repeat(a[..., :1], 3, axis=-1)
    return np.ascontiguousarray(a[..., :3])


def compare(a: Any, b: Any, *, labels: Sequence[str] = ("a", "b"), gap: int = 4) -> Comparison:
    """Compares two images of one size (arrays, PIL images, :class:`Image`,
    renders; float arrays are linear colour) as ``parvo compare`` does:
    PSNR and MSE of the sRGB codes and of linear values, the largest
    error, SSIM (11x11 Gaussian). The result also holds ``image``: ``a``,
    ``b`` and the error heat map side by side, ``gap`` pixels apart, which
    Jupyter shows::

        cmp = parvo.compare(parvo.render(s, filter="trilinear"),
                            parvo.render(s, filter="ewa"), labels=("trilinear", "ewa"))
        cmp.psnr, cmp.ssim
    """
    if len(labels) != 2:
        raise ValueError(f"labels: expected 2 names, got {len(labels)}")
    ta, tb = _texels(a, "a"), _texels(b, "b")
    metrics = _parvo.compare_images(ta, tb)
    gap = max(0, int(gap))
    pa, pb = _rgb8(ta), _rgb8(tb)
    h = pa.shape[0]
    space = np.full((h, gap, 3), 255, dtype=np.uint8)
    side = np.concatenate([pa, space, pb, space, metrics["heatmap"]], axis=1)
    return Comparison(metrics, side, labels)
