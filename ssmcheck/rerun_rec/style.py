"""Colours and the static annotation context of a recording (pure numpy + rerun archetypes)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

#: One distinct colour per ISO/TS 15066 body region (RGB, 0-255); other regions cycle through it.
REGION_PALETTE: dict[str, tuple[int, int, int]] = {
    "skull_forehead": (230, 25, 75),
    "face": (245, 130, 48),
    "neck": (255, 225, 25),
    "back_shoulders": (210, 245, 60),
    "chest": (60, 180, 75),
    "abdomen": (70, 240, 240),
    "pelvis": (0, 130, 200),
    "upper_arm": (145, 30, 180),
    "lower_arm": (240, 50, 230),
    "hand": (250, 190, 212),
    "thigh": (170, 110, 40),
    "lower_leg": (128, 128, 0),
}
_FALLBACK = list(REGION_PALETTE.values())

GREY = (150, 150, 150)
VIOLATION_RED = (255, 0, 0)


def region_color(name: str, index: int) -> tuple[int, int, int]:
    """The colour of a body region: its palette entry, or a palette colour chosen by index."""
    return REGION_PALETTE.get(name, _FALLBACK[index % len(_FALLBACK)])


def annotation_context(region_names: Sequence[str]) -> rr.AnnotationContext:
    """class id = region index (CellConfig.region_names() order) -> label and colour."""
    return rr.AnnotationContext(
        [
            rr.AnnotationInfo(id=i, label=name, color=region_color(name, i))
            for i, name in enumerate(region_names)
        ]
    )


def utilisation_colors(util: np.ndarray) -> np.ndarray:
    """RGB (N, 3) uint8 for utilisations: green at 0, yellow at 0.5, red at >= 1, grey for nan.

    util: (N,) dimensionless v/allowed; inf counts as >= 1.
    """
    u = np.asarray(util, dtype=float)
    x = np.clip(np.nan_to_num(u, nan=0.0, posinf=1.0), 0.0, 1.0)
    red = np.clip(2.0 * x, 0.0, 1.0)
    green = np.clip(2.0 * (1.0 - x), 0.0, 1.0)
    rgb = np.stack([red, green, np.zeros_like(x)], axis=-1) * 255.0
    rgb[np.isnan(u)] = GREY
    return rgb.astype(np.uint8)
