"""What the descriptors read of a configuration.

The descriptors depend on no tracker: they take any object with these attributes, of which the
tracker's :class:`~tosd_track.tracker.config.TrackerConfig` is one.
"""

from __future__ import annotations

from typing import Protocol

__all__ = ["DescriptorConfig"]


class DescriptorConfig(Protocol):
    """The descriptor settings (units and ranges: :class:`~tosd_track.tracker.config.TrackerConfig`)."""

    @property
    def cues(self) -> tuple[str, ...]:
        """The cues by name (:data:`~tosd_track.descriptors.fusion.CUES`)."""

    @property
    def w_shape(self) -> float:
        """Weight of the shape cue in the fused descriptor."""

    @property
    def w_color(self) -> float:
        """Weight of the colour cue in the fused descriptor."""

    @property
    def color_bins(self) -> tuple[int, int, int]:
        """HSV bins (hue, saturation, value)."""

    @property
    def shape_radial_bins(self) -> int:
        """Radial bins of the centre->point polar histogram."""

    @property
    def shape_angular_bins(self) -> int:
        """Angular bins of the centre->point polar histogram."""

    @property
    def shape_points(self) -> int:
        """Salient points per object."""

    @property
    def shape_neighbors(self) -> int:
        """Point->point edges per point."""

    @property
    def shape_prune(self) -> float:
        """Edges weaker than this fraction of the strongest are pruned."""

    @property
    def salient_detector(self) -> str:
        """The interior salient-point detector (:data:`~tosd_track.descriptors.keypoints.DETECTORS`)."""
