"""Submission archives for the evaluation servers (GOT-10k test, TrackingNet test): what each
server takes (:mod:`.servers`), result lines read with bounds (:mod:`.lines`), an archive
written (:mod:`.pack`) or checked (:mod:`.check`)."""

from .check import CheckResult, check_archive
from .lines import LINE_BYTES, MAX_FRAMES
from .pack import PACK_MARK, PackResult, pack
from .servers import SERVERS, Server, SubmissionSequence, read_test_sequences

__all__ = [
    "LINE_BYTES",
    "MAX_FRAMES",
    "PACK_MARK",
    "SERVERS",
    "CheckResult",
    "PackResult",
    "Server",
    "SubmissionSequence",
    "check_archive",
    "pack",
    "read_test_sequences",
]
