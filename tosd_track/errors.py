"""Exceptions raised for bad input.

Every error a user can cause by handing us a bad file, box or option is a subclass of
:class:`TosdError`, itself a :class:`ValueError`, and its message is one line naming the file,
line, box or value at fault. The command line prints that line and exits non-zero.
"""

from __future__ import annotations

__all__ = [
    "BoxError",
    "ConfigError",
    "DatasetError",
    "ExecutorError",
    "FrameError",
    "InputPathError",
    "OutputError",
    "ResultFormatError",
    "SubmissionError",
    "TosdError",
    "TrackerStateError",
]


class TosdError(ValueError):
    """Base class of every input error raised by tosd-track."""


class DatasetError(TosdError):
    """A dataset folder, annotation file or dataset JSON is missing or malformed."""


class ExecutorError(TosdError):
    """The machines a benchmark ran on went away (a Ray cluster with no CPU left, or lost);
    the runs already finished are kept."""


class FrameError(TosdError):
    """An image or video cannot be read, or a frame has an unexpected shape."""


class ResultFormatError(TosdError):
    """A tracker result file is malformed or does not fit its ground truth."""


class BoxError(TosdError):
    """A bounding box is malformed, empty, non-finite or outside the image."""


class ConfigError(TosdError):
    """A configuration file or value is invalid."""


class TrackerStateError(TosdError):
    """A tracker method was called in the wrong state (e.g. ``update`` before ``init``)."""


class InputPathError(TosdError):
    """A path that is not inside the folder a server may read (``..``, an absolute path, a
    symbolic link out of it), or that is not there."""


class OutputError(TosdError):
    """An output folder cannot be made or written, or another run is writing to it."""


class SubmissionError(TosdError):
    """Results to pack, or a submission archive, do not fit an evaluation server's rules;
    ``problems`` holds one line per problem."""

    def __init__(self, message: str, problems: tuple[str, ...] | list[str] = ()) -> None:
        super().__init__(message)
        self.problems = tuple(problems) or (message,)
