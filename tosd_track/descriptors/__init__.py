"""TOSD object descriptors: shape (salient-point graph in polar coordinates), colour (normalized
HSV statistics in the mask) and their fusion. All functions are batched over candidates."""

from .color import color_descriptors, hsv_bin_index
from .fusion import fuse, similarity
from .shape import attention_centre, salient_points, shape_descriptors

__all__ = [
    "attention_centre",
    "color_descriptors",
    "fuse",
    "hsv_bin_index",
    "salient_points",
    "shape_descriptors",
    "similarity",
]
