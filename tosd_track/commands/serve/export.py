"""A job's result written into ``serve --out`` as ``track`` writes it: ``<name>.csv``,
``<name>.txt`` (OTB), ``<name>.mp4`` (annotated) and ``<name>.json`` (which frames were set by
hand, with which box and tracker), all four renamed into place together once complete, under
the output folder's lock and manifest (:mod:`tosd_track.files.outputs`)."""

from __future__ import annotations

import json
from pathlib import Path

from ...errors import FrameError
from ...files.outputs import OutputManifest, StagedFiles, output_folder, refuse_inputs
from ...results.otb import otb_result_text
from ..annotate import VideoWriter, draw_result
from .jobs import Job

__all__ = ["export_job"]


def _segments(job: Job) -> list[dict[str, object]]:
    chain: list[Job] = []
    j: Job | None = job
    while j is not None:
        chain.append(j)
        j = j.after
    rows = job.rows()
    out = []
    for j in reversed(chain):
        frames = [r.frame for r in rows if r.frame >= j.start]
        nxt = [k.start for k in chain if k.start > j.start]
        end = min([*nxt, (frames[-1] + 1) if frames else j.start])
        if end > j.start:
            out.append({"start": j.start, "end": end, "box": list(j.box), "tracker": j.tracker})
    return out


def export_job(job: Job, out: Path, video: bool = True, force: bool = False) -> list[Path]:
    """Write ``job``'s frames (those it holds, from its first) into ``out``; the files written.
    A file there that tosd-track did not write is refused unless ``force``; an input never
    replaced (:class:`~tosd_track.errors.OutputError`)."""
    rows = job.rows()
    if not rows:
        raise FrameError(f"job {job.id}: no frames to export")
    clip, name = job.clip, job.clip.name
    with output_folder(out) as folder:
        finals = [folder / f"{name}{s}" for s in (".csv", ".txt", ".json")]
        if video:
            finals.append(folder / f"{name}.mp4")
        inputs: list[Path] = list(clip.files)
        if isinstance(clip.source, Path):
            inputs.append(clip.source)
        refuse_inputs(finals, inputs)
        manifest = OutputManifest(folder)
        manifest.refuse_foreign(finals, force)
        with StagedFiles(manifest, name) as staged:
            staged.path(finals[0]).write_text(job.csv_text(), newline="")
            staged.path(finals[1]).write_text(otb_result_text([r.box for r in rows]))
            summary = {
                "input": job.input,
                "frames": [rows[0].frame, rows[-1].frame],
                "hand": [r.frame for r in rows if r.hand],
                "segments": _segments(job),
            }
            staged.path(finals[2]).write_text(json.dumps(summary, indent=1) + "\n")
            if video:
                writer = VideoWriter(staged.path(finals[3]), clip.fps)
                try:
                    for r in rows:
                        frame = clip.frame(r.frame)
                        writer.write(draw_result(frame, r.result, r.frame, r.box))
                finally:
                    writer.close()
    return finals
