"""Tracker result files in the field's layouts (pysot/got10k OTB, VOT toolkit baseline)."""

from .otb import find_result_file, read_otb_result, write_otb_result
from .vot import read_vot_result, vot_result_path, write_vot_result

__all__ = [
    "find_result_file",
    "read_otb_result",
    "read_vot_result",
    "vot_result_path",
    "write_otb_result",
    "write_vot_result",
]
