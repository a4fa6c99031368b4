"""Scorers: pure functions over arrays of boxes, polygons and per-frame codes."""

from .ope import OPEScore, evaluate_ope, score_sequence
from .overlap import box_iou, center_error, normalized_center_error, region_overlap
from .vot import Trajectory, VOTScore, eao_curve, evaluate_vot

__all__ = [
    "OPEScore",
    "Trajectory",
    "VOTScore",
    "box_iou",
    "center_error",
    "eao_curve",
    "evaluate_ope",
    "evaluate_vot",
    "normalized_center_error",
    "region_overlap",
    "score_sequence",
]
