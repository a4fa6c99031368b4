"""Dataset readers: OTB and VOT layouts, and plain frame sources."""

from .frames import FolderSource, VideoSource, open_frames
from .otb import OTB_SPANS, FrameSpan, load_otb, load_otb_sequence
from .pysot_json import load_pysot_json
from .sequence import Sequence, read_image, select_sequences
from .vot import load_vot, load_vot_sequence

__all__ = [
    "OTB_SPANS",
    "FolderSource",
    "FrameSpan",
    "Sequence",
    "VideoSource",
    "load_otb",
    "load_otb_sequence",
    "load_pysot_json",
    "load_vot",
    "load_vot_sequence",
    "open_frames",
    "read_image",
    "select_sequences",
]
