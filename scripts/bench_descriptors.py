"""Descriptor study (the paper's Tables 6 and 7) for the shape, colour and fused descriptors.

    python scripts/bench_descriptors.py ../shared/data/otb [--per-sequence 8] [--warps 5]

Objects: ground-truth boxes of the OTB sequences (``--per-sequence`` frames each), resampled so
that the object is ~40 px across, cut out by the project's segmenter (superpixels grouped by the
object's colour likelihood against its surroundings). Each object is warped ``--warps`` times by
a random homography (rotation +-30 deg, scale 0.8-1.25, mild perspective) with a brightness,
contrast and gamma change and a blur, and segmented again in the warped image. Positive pairs:
an object and its warps; negatives: an object and the warps of objects from other sequences
(the other frames of a sequence show the same target). Reported for each
descriptor: mean and std of the similarity of positives and negatives, their gap, Recall@1/5/10
of matching every warp against its object and all objects of the other sequences, and the ROC AUC of positive vs negative pairs.
Seeded: the same figures on every run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_otb, select_sequences
from tosd_track.descriptors import hsv_bin_index
from tosd_track.descriptors.augment import random_view
from tosd_track.descriptors.learned import WEIGHTS, TOSDNet, prepare_inputs
from tosd_track.descriptors.objects import ObjectDescriptors, describe_masks
from tosd_track.execution.threads import single_thread
from tosd_track.metrics.matching import matching_metrics
from tosd_track.tracker.config import TrackerConfig, load_config
from tosd_track.tracker.geometry import is_grey, object_crop
from tosd_track.tracker.segmentation import Segmenter, SuperpixelSegmenter, segment_object


def _describe(
    img: np.ndarray,
    window: np.ndarray,
    cfg: TrackerConfig,
    seg: Segmenter,
    grey_image: bool,
    net: TOSDNet | None = None,
) -> dict[str, Any]:
    """Hand-crafted descriptors, and the learned ones too when ``net`` is given."""
    idx = hsv_bin_index(img, cfg.color_bins, grey_image)
    masks = segment_object(img, window, seg, cfg.color_bins, cfg.mask_likelihood, grey_image)[None]
    grey = np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    out: dict[str, Any] = {"hand": describe_masks(grey, idx, masks, window[None], cfg, grey_image)}
    if net is not None:
        import torch

        with torch.no_grad():
            out["learned"] = net(*prepare_inputs(img, masks, window[None], cfg, grey_image))
    return out


def _part(d: Any, kind: str) -> Any:
    """A descriptor of ``kind`` (``shape``, ``color``, ``fused``): hand-crafted or learned."""
    return d.part(kind) if isinstance(d, ObjectDescriptors) else getattr(d, kind)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--per-sequence", type=int, default=8)
    ap.add_argument("--warps", type=int, default=5)
    ap.add_argument("--config", default="fusion")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sequences", nargs="+", help="only these sequences (default: all)")
    ap.add_argument(
        "--learned",
        nargs="?",
        const=str(WEIGHTS),
        default=None,
        help="also the learned descriptors (shipped weights, or a path)",
    )
    args = ap.parse_args()
    with single_thread():
        study(args)


def study(args: argparse.Namespace) -> None:
    """The study's objects, their warps, and the table (one thread for OpenCV and torch)."""
    net = TOSDNet.load(args.learned) if args.learned else None
    cfg = load_config(args.config)
    seg = SuperpixelSegmenter(cfg.superpixel_size)
    rng = np.random.default_rng(args.seed)
    kinds = [("hand", k) for k in ("shape", "color", "fused")]
    if net is not None:
        kinds += [("learned", k) for k in ("shape", "color", "fused")]
    gallery: dict[tuple[str, str], list[np.ndarray]] = {k: [] for k in kinds}
    queries: dict[tuple[str, str], list[np.ndarray]] = {k: [] for k in kinds}
    owner, seq_of = [], []
    seqs = select_sequences(load_otb(args.data), args.sequences)
    for s_id, seq in enumerate(seqs):
        for i in np.linspace(0, len(seq) - 1, args.per_sequence).astype(int):
            frame = seq.frame(int(i))
            grey_image = is_grey(frame)
            crop, win = object_crop(frame, seq.boxes[i], cfg.template_px)
            d = _describe(crop, win, cfg, seg, grey_image, net)
            for src, k in gallery:
                gallery[(src, k)].append(np.asarray(_part(d[src], k)[0]))
            seq_of.append(s_id)
            for _ in range(args.warps):
                wimg, wwin, _ = random_view(crop, win, rng)
                q = _describe(wimg, wwin, cfg, seg, grey_image, net)
                for src, k in queries:
                    queries[(src, k)].append(np.asarray(_part(q[src], k)[0]))
                owner.append(len(gallery[("hand", "fused")]) - 1)
    owner_arr, seq_arr = np.array(owner), np.array(seq_of)
    if net is not None:
        # inference time of the learned model, batched as the tracker batches a frame's candidates
        import torch

        crop, win = object_crop(seqs[0].frame(0), seqs[0].boxes[0], cfg.template_px)
        masks = np.repeat(np.ones(crop.shape[:2], bool)[None], 5, axis=0)
        inputs = prepare_inputs(crop, masks, np.repeat(win[None], 5, axis=0), cfg)
        with torch.no_grad():
            t0 = time.perf_counter()
            for _ in range(50):
                net(*inputs)
            per = (time.perf_counter() - t0) / 250 * 1000
        print(
            f"learned model: {sum(p.numel() for p in net.parameters()):,} parameters, "
            f"{per:.2f} ms per object (batches of 5, one thread)"
        )
    n = len(gallery[("hand", "fused")])
    print(f"{n} objects, {len(owner_arr)} warped queries ({args.warps} per object)\n")
    print("| descriptor | pos mean ± std | neg mean ± std | gap | R@1 | R@5 | R@10 | AUC |")
    print("|---|---|---|---|---|---|---|---|")
    for src, k in kinds:
        m = matching_metrics(
            np.stack(gallery[(src, k)]), np.stack(queries[(src, k)]), owner_arr, seq_arr
        )
        print(
            f"| {k} ({src}) | {m.pos.mean():.3f} ± {m.pos.std():.3f} | "
            f"{m.neg.mean():.3f} ± {m.neg.std():.3f} | {m.gap:.3f} | {m.recall[1]:.3f} | "
            f"{m.recall[5]:.3f} | {m.recall[10]:.3f} | {m.auc:.3f} |"
        )


if __name__ == "__main__":
    main()
