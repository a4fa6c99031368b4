"""Scorers: pure functions over arrays of boxes, polygons and per-frame codes."""

from ..regions.overlap import (
    box_iou,
    center_error,
    normalized_center_error,
    region_overlap,
)
from ..regions.raster import PysotRaster, RasterRules, VOTRaster, raster_overlap
from .ope import OPEScore, evaluate_ope, score_sequence
from .vot import (
    PysotConvention,
    ScoringConvention,
    Trajectory,
    VOTConvention,
    VOTScore,
    eao_curve,
    evaluate_vot,
    scoring_convention,
)

__all__ = [
    "OPEScore",
    "PysotConvention",
    "PysotRaster",
    "RasterRules",
    "ScoringConvention",
    "Trajectory",
    "VOTConvention",
    "VOTRaster",
    "VOTScore",
    "box_iou",
    "center_error",
    "eao_curve",
    "evaluate_ope",
    "evaluate_vot",
    "normalized_center_error",
    "raster_overlap",
    "region_overlap",
    "score_sequence",
    "scoring_convention",
]
