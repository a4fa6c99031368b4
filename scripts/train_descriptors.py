"""Self-supervised training of the learned TOSD descriptors (paper §3.3).

    python scripts/train_descriptors.py ../shared/data/vot --steps 600 --seed 0

Data: objects cut out by the project's own segmenter (SLIC superpixels) from scikit-image's
bundled sample images, and the VOT sequences' ground-truth objects (every 5th frame, segmented
as the tracker does); never the OTB sequences, which are the tracking benchmark. A positive pair
is an object and its random homography (rotation +-45 deg, scale 0.75-1.33, perspective) with
a brightness/contrast/gamma change and a blur; the other objects of the batch are negatives.

Losses (the paper's, with its weights):
* object level: NT-Xent on the fused descriptor + 1.0 x NT-Xent on shape + 0.7 x (1 - cos) on
  colour;
* low level: convex-hull IoU of the salient points + 0.5 x KL of the HSV histograms + 0.9 x
  (1 - cos) of the point embeddings of matched points (the anchor's points mapped by the known
  homography). Our salient points and histograms are not learned, so the first two terms are
  reported but carry no gradient.
Seeded; the weights go to ``tosd_track/weights/tosd_descriptor.pt``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_vot
from tosd_track.descriptors import augment
from tosd_track.descriptors.learned import WEIGHTS, TOSDNet, n_parameters, prepare_inputs
from tosd_track.descriptors.losses import object_level_loss, point_level_loss
from tosd_track.execution.threads import single_thread
from tosd_track.tracker.config import TrackerConfig, load_config
from tosd_track.tracker.geometry import is_grey, object_crop
from tosd_track.tracker.segmentation import Segmenter, SuperpixelSegmenter, segment_object

SKIMAGE = (
    "astronaut",
    "chelsea",
    "coffee",
    "rocket",
    "immunohistochemistry",
    "hubble_deep_field",
    "colorwheel",
    "logo",
    "coins",
    "camera",
    "clock",
    "horse",
    "retina",
    "cell",
)
CROP = 2.5


def _crop(
    img: np.ndarray, mask: np.ndarray, box: np.ndarray, px: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`object_crop` of ``img``, and of ``mask`` by the same resampling but
    nearest-neighbour (zero outside the image): crop, mask, window."""
    crop, win = object_crop(img, box, px, CROP)
    x, y, w, h = box
    f = px / np.sqrt(w * h)  # object_crop's scale
    hc, wc = crop.shape[:2]
    m = np.array([[f, 0, (wc - 1) / 2 - f * (x + w / 2)], [0, f, (hc - 1) / 2 - f * (y + h / 2)]])
    mk = cv2.warpAffine(mask.astype(np.uint8), m, (wc, hc), flags=cv2.INTER_NEAREST) > 0
    return crop, mk, win


def collect_objects(vot_root: Path | None, px: int, rng: np.random.Generator) -> list[tuple]:
    """(crop, mask, window, grey) of every training object."""
    from skimage import data

    cfg = load_config("fusion")
    objects = []
    for name in SKIMAGE:
        img = getattr(data, name)()
        rgb = img[..., :3] if img.ndim == 3 else np.stack([img] * 3, -1).astype(np.uint8)
        img = np.asarray(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), dtype=np.uint8)  # all uint8
        grey_image = is_grey(img)
        size = max(min(img.shape[:2]) // 6, 16)
        labels = SuperpixelSegmenter(size, iterations=4).segment(img)
        for lab in rng.permutation(int(labels.max()) + 1)[:12]:
            mask = labels == lab
            ys, xs = np.nonzero(mask)
            if len(xs) < 200:
                continue
            box = np.array(
                [xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1], float
            )
            objects.append((*_crop(img, mask, box, px), grey_image))
    if vot_root is not None:
        seg = SuperpixelSegmenter(cfg.superpixel_size)
        for seq in load_vot(vot_root):
            for i in range(0, len(seq), 5):
                frame = seq.frame(i)
                crop, win = object_crop(frame, seq.boxes[i], px, CROP)
                mask = segment_object(crop, win, seg, cfg.color_bins, cfg.mask_likelihood)
                objects.append((crop, mask, win, False))
    return objects


def random_view(
    img: np.ndarray,
    mask: np.ndarray,
    win: np.ndarray,
    rng: np.random.Generator,
    segmenter: Segmenter | None = None,
    cfg: TrackerConfig | None = None,
    grey_image: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A positive view of an object (:func:`tosd_track.descriptors.augment.random_view`, ``TRAINING``
    ranges): image, mask, box, homography. The box is that of the warped mask.

    With a ``segmenter`` (and the ``cfg`` giving its colour bins and mask threshold), the view's
    mask is cut out again by the segmenter in the warped image (as the tracker and the
    descriptor study see it) instead of being the warped mask, so the shape branch learns to
    live with segmentation noise.
    """
    view, _, hom = augment.random_view(img, win, rng, augment.TRAINING)
    h, w = img.shape[:2]
    mk = cv2.warpPerspective(mask.astype(np.uint8), hom, (w, h), flags=cv2.INTER_NEAREST) > 0
    ys, xs = np.nonzero(mk) if mk.any() else (np.array([h // 2]), np.array([w // 2]))
    box = np.array([xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1], float)
    if segmenter is not None:
        cfg = cfg or TrackerConfig()
        mk = segment_object(view, box, segmenter, cfg.color_bins, cfg.mask_likelihood, grey_image)
    return view, mk, box, hom


def _hull_iou(p: np.ndarray, q: np.ndarray) -> float:
    if len(p) < 3 or len(q) < 3:
        return 0.0
    hp, hq = cv2.convexHull(p.astype(np.float32)), cv2.convexHull(q.astype(np.float32))
    inter, _ = cv2.intersectConvexConvex(hp, hq)
    union = cv2.contourArea(hp) + cv2.contourArea(hq) - inter
    return float(inter / union) if union > 0 else 0.0


def batch(
    objects: list[tuple],
    ids: np.ndarray,
    cfg: TrackerConfig,
    rng: np.random.Generator,
    seg: Segmenter | None = None,
) -> tuple[list[torch.Tensor], list[torch.Tensor], list[torch.Tensor], np.ndarray]:
    from tosd_track.descriptors.shape import salient_points

    anchors, positives, matched, low = [], [], [], []
    for i in ids:
        crop, mask, win, grey_image = objects[i]
        a = prepare_inputs(crop, mask[None], win[None], cfg, grey_image)
        img_b, mask_b, win_b, hom = random_view(crop, mask, win, rng, seg, cfg, grey_image)
        b = prepare_inputs(img_b, mask_b[None], win_b[None], cfg, grey_image)
        pa = a[0][0][a[1][0] > 0].numpy()
        mapped = cv2.perspectiveTransform(pa[None].astype(np.float64), hom)[0] if len(pa) else pa
        m = prepare_inputs(img_b, mask_b[None], win_b[None], cfg, grey_image, points=[mapped])
        grey_b = np.asarray(cv2.cvtColor(img_b, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
        qb, _ = salient_points(grey_b, mask_b, cfg.shape_points)
        ha, hb = a[3][0].numpy() ** 2 + 1e-6, b[3][0].numpy() ** 2 + 1e-6  # back to probabilities
        kl = float(np.sum(ha / ha.sum() * np.log((ha / ha.sum()) / (hb / hb.sum()))))
        low.append((_hull_iou(mapped, qb), kl))
        anchors.append(a)
        positives.append(b)
        matched.append(m)
    cat = lambda xs: [torch.cat([x[j] for x in xs]) for j in range(4)]  # noqa: E731
    return cat(anchors), cat(positives), cat(matched), np.array(low)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vot", nargs="?", type=Path, help="VOT dataset folder (optional extra objects)")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=WEIGHTS)
    ap.add_argument(
        "--fusion",
        choices=["mlp", "weighted"],
        default="weighted",
        help="fusion head: learned weights of the two descriptors (default) or an MLP",
    )
    ap.add_argument(
        "--warped-masks",
        action="store_true",
        help="positive views keep the warped mask instead of being segmented again",
    )
    args = ap.parse_args()
    with single_thread():
        train(args)


def train(args: argparse.Namespace) -> None:
    """Collect the objects, train (one thread) and save the weights."""
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    cfg = load_config("fusion")
    t0 = time.perf_counter()
    objects = collect_objects(args.vot, cfg.template_px, rng)
    seg = None if args.warped_masks else SuperpixelSegmenter(cfg.superpixel_size)
    config = {"hist_bins": int(np.prod(cfg.color_bins)), "fusion": args.fusion}
    net = TOSDNet(**config)
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, args.steps)
    print(
        f"{len(objects)} objects; {n_parameters(net)} parameters; data in {time.perf_counter() - t0:.1f} s"
    )
    for step in range(1, args.steps + 1):
        ids = rng.choice(len(objects), size=min(args.batch, len(objects)), replace=False)
        a, b, m, low = batch(objects, ids, cfg, rng, seg)
        oa, ob, om = net(*a), net(*b), net(*m)
        obj = object_level_loss(oa, ob, alpha=1.0, beta=0.7)
        point = point_level_loss(oa, om, (a[1] > 0) & (m[1] > 0))
        hull, kl = float(np.mean(1 - low[:, 0])), float(np.mean(low[:, 1]))
        loss = obj + 0.9 * point  # the hull and KL terms are constants here (see the docstring)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 50 == 0 or step == 1:
            low_level = hull + 0.5 * kl + 0.9 * float(point.detach())
            print(
                f"step {step:4d}  object-level {obj.item():.3f}  low-level {low_level:.3f} "
                f"(hull 1-IoU {hull:.3f}, KL {kl:.3f}, point 1-cos {point.item():.3f})  "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )
    net.save(args.out, config)
    print(
        f"weights: {args.out} ({args.out.stat().st_size / 1e6:.2f} MB), {time.perf_counter() - t0:.0f} s in all"
    )


if __name__ == "__main__":
    main()
