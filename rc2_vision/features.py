"""Feature extraction from rgb8 images: coloured blobs, their centroids and image moments.

A blob of colour c is the largest 8-connected region of pixels whose hue lies within ``hue_tol``
of c's hue with enough saturation and value (so a disc keeps its label when it is lit or in
shade). Its centroid is (m10/m00, m01/m00) of the region: the region's moments average over
every pixel of it, so the centroid is sub-pixel (for a disc of radius r pixels the quantisation
error of the centroid is of order 1/r pixel, checked on rendered images in tests).

Image moments (002 eq. (168)): m_ij = sum over the region of u^i v^j (pixels), central moments
mu_ij about the centroid, and the orientation 0.5 atan2(2 mu11, mu20 - mu02) of the region's
principal axis.

The order of the features is the order of the requested colours, so it never depends on where
the blobs are; for several blobs of one colour :func:`order_by_angle` gives a stable cyclic order.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Default disc colours of rc2_sim.targets.PlanarTarget (red, green, blue, yellow, magenta, cyan).
DEFAULT_COLOURS: tuple[tuple[float, float, float], ...] = (
    (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0))


@dataclass(frozen=True)
class Moments:
    """Moments of an image region [pixels].

    Attributes:
        m00, m10, m01, m20, m11, m02: raw moments sum u^i v^j.
        mu20, mu11, mu02: central moments.
    """

    m00: float
    m10: float
    m01: float
    m20: float
    m11: float
    m02: float
    mu20: float
    mu11: float
    mu02: float

    @property
    def centroid(self) -> tuple[float, float]:
        """(u, v) = (m10, m01) / m00."""
        return (self.m10 / self.m00, self.m01 / self.m00)

    @property
    def orientation(self) -> float:
        """Principal-axis angle 0.5 atan2(2 mu11, mu20 - mu02) [rad] (image axes, v down)."""
        return 0.5 * math.atan2(2.0 * self.mu11, self.mu20 - self.mu02)


def image_moments(mask: ArrayLike) -> Moments:
    """Moments of a binary (or grey-level weighted) region; pixel centres at integer (u, v)."""
    m = cv2.moments(np.ascontiguousarray(np.asarray(mask, dtype=np.float32)), binaryImage=False)
    return Moments(m["m00"], m["m10"], m["m01"], m["m20"], m["m11"], m["m02"], m["mu20"], m["mu11"], m["mu02"])


@dataclass(frozen=True)
class Blob:
    """One detected blob: centroid [pixels], area [pixels] and moments."""

    u: float
    v: float
    area: float
    moments: Moments


def _hue_opencv(rgb: tuple[float, float, float]) -> float:
    px = np.array([[[round(255 * c) for c in rgb]]], dtype=np.uint8)
    return float(cv2.cvtColor(px, cv2.COLOR_RGB2HSV)[0, 0, 0])


@dataclass(frozen=True)
class BlobDetector:
    """Coloured-blob detector for rgb8 images.

    Attributes:
        colours: RGB colours in [0, 1], one per expected blob, in feature order.
        hue_tol: hue tolerance in OpenCV units (hue range 0-180).
        min_saturation, min_value: thresholds (0-255) below which a pixel is background.
        min_area: smallest blob [pixels]; a smaller or missing one is reported as ``None``.
    """

    colours: tuple[tuple[float, float, float], ...] = DEFAULT_COLOURS[:4]
    hue_tol: float = 10.0
    min_saturation: int = 90
    min_value: int = 30
    min_area: int = 4

    def __post_init__(self) -> None:
        if not self.colours:
            raise ValueError("at least one blob colour is needed")
        for c in self.colours:
            if len(c) != 3 or not all(0.0 <= x <= 1.0 for x in c) or max(c) - min(c) < 0.3:
                raise ValueError(f"blob colour {c} must be a saturated RGB triple in [0, 1]")
        hues = [_hue_opencv(c) for c in self.colours]
        for i in range(len(hues)):
            for j in range(i + 1, len(hues)):
                d = abs(hues[i] - hues[j])
                if min(d, 180.0 - d) <= 2 * self.hue_tol:
                    raise ValueError(f"blob colours {self.colours[i]} and {self.colours[j]} are closer in hue "
                                     f"than 2 hue_tol = {2 * self.hue_tol}")
        if not 0 < self.hue_tol < 45:
            raise ValueError(f"hue_tol {self.hue_tol} must be in (0, 45)")

    def masks(self, rgb: NDArray[np.uint8]) -> list[NDArray[np.uint8]]:
        """One 0/1 mask per colour (all matching pixels, before the connected-component choice)."""
        img = check_rgb8(rgb)
        hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
        h = hsv[:, :, 0].astype(np.int16)
        ok = (hsv[:, :, 1] >= self.min_saturation) & (hsv[:, :, 2] >= self.min_value)
        out = []
        for c in self.colours:
            d = np.abs(h - round(_hue_opencv(c)))
            d = np.minimum(d, 180 - d)
            out.append(((d <= self.hue_tol) & ok).astype(np.uint8))
        return out

    def detect(self, rgb: NDArray[np.uint8]) -> list[Blob | None]:
        """The largest blob of each colour, in the order of ``colours`` (``None`` when not found)."""
        blobs: list[Blob | None] = []
        for mask in self.masks(rgb):
            n, labels, stats, _c = cv2.connectedComponentsWithStats(mask, connectivity=8)
            if n <= 1:
                blobs.append(None)
                continue
            k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            if stats[k, cv2.CC_STAT_AREA] < self.min_area:
                blobs.append(None)
                continue
            x0, y0 = int(stats[k, cv2.CC_STAT_LEFT]), int(stats[k, cv2.CC_STAT_TOP])
            w, hgt = int(stats[k, cv2.CC_STAT_WIDTH]), int(stats[k, cv2.CC_STAT_HEIGHT])
            roi = (labels[y0:y0 + hgt, x0:x0 + w] == k).astype(np.float32)
            m = image_moments(roi)
            # moments of the ROI, shifted to full-image coordinates
            u, v = m.centroid
            mom = Moments(m.m00, m.m10 + x0 * m.m00, m.m01 + y0 * m.m00,
                          m.m20 + 2 * x0 * m.m10 + x0 * x0 * m.m00,
                          m.m11 + x0 * m.m01 + y0 * m.m10 + x0 * y0 * m.m00,
                          m.m02 + 2 * y0 * m.m01 + y0 * y0 * m.m00, m.mu20, m.mu11, m.mu02)
            blobs.append(Blob(u + x0, v + y0, float(m.m00), mom))
        return blobs

    def detect_many(self, rgb: NDArray[np.uint8], n: int, colour: int = 0) -> list[Blob]:
        """The ``n`` largest blobs of one colour (fewer when fewer are found), largest first."""
        mask = self.masks(rgb)[colour]
        count, labels, stats, _c = cv2.connectedComponentsWithStats(mask, connectivity=8)
        order = sorted(range(1, count), key=lambda k: -int(stats[k, cv2.CC_STAT_AREA]))
        out = []
        for k in order[:n]:
            if stats[k, cv2.CC_STAT_AREA] < self.min_area:
                break
            m = image_moments((labels == k).astype(np.float32))
            out.append(Blob(m.centroid[0], m.centroid[1], float(m.m00), m))
        return out

    def points(self, rgb: NDArray[np.uint8]) -> FloatArray | None:
        """(N, 2) centroids in colour order, or ``None`` when any blob is missing."""
        blobs = self.detect(rgb)
        if any(b is None for b in blobs):
            return None
        return np.array([[b.u, b.v] for b in blobs if b is not None])


def check_rgb8(rgb: ArrayLike) -> NDArray[np.uint8]:
    """Validate an (H, W, 3) uint8 image.

    Raises:
        ValueError: another shape or dtype.
    """
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8 or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"expected an rgb8 image (H, W, 3) uint8, got shape {img.shape} dtype {img.dtype}")
    return np.ascontiguousarray(img)


def order_by_angle(uv: ArrayLike) -> FloatArray:
    """Points sorted by angle about their centroid (counter-clockwise in the image, starting at +u)."""
    p = np.atleast_2d(np.asarray(uv, dtype=float))
    c = p.mean(axis=0)
    ang = np.arctan2(-(p[:, 1] - c[1]), p[:, 0] - c[0]) % (2 * math.pi)
    out: FloatArray = p[np.argsort(ang, kind="stable")]
    return out


def colours_from_rgba(rgba: Sequence[Sequence[float]]) -> tuple[tuple[float, float, float], ...]:
    """RGB triples of a list of RGBA colours."""
    return tuple((float(c[0]), float(c[1]), float(c[2])) for c in rgba)


def match_to_previous(previous: ArrayLike, current: ArrayLike) -> FloatArray:
    """``current`` points reordered to follow ``previous`` (the permutation of least total squared distance).

    Keeps the order of same-coloured features stable from frame to frame while each point moves less
    than half the distance between neighbours per frame. Exhaustive over permutations (n <= 8).
    """
    prev = np.atleast_2d(np.asarray(previous, dtype=float))
    cur = np.atleast_2d(np.asarray(current, dtype=float))
    if prev.shape != cur.shape or len(cur) > 8:
        raise ValueError(f"cannot match {cur.shape} points to {prev.shape} (at most 8)")
    D = ((prev[:, None, :] - cur[None, :, :]) ** 2).sum(axis=2)
    best = min(itertools.permutations(range(len(cur))), key=lambda pm: sum(D[i, j] for i, j in enumerate(pm)))
    out: FloatArray = cur[list(best)]
    return out
