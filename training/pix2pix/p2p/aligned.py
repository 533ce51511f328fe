"""Aligned (sketch, teacher) pairs as torch batches for train.py (after the
original's data/aligned_dataset.py): the training and validation sets at the
training size, the data order and the jitter.

The batch of step s depends only on (--seed, s): the epoch's order is drawn
from (seed, epoch) and the crop from (seed, s), never from the global RNG, so
an interrupted and resumed run sees the same batches as an uninterrupted one.
"""

from __future__ import annotations

import logging

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from . import data as D

log = logging.getLogger(__name__)


def step_rng(seed: int, step: int) -> torch.Generator:
    # Jitter for step s depends only on (seed, s): a resumed run sees the same crops.
    return torch.Generator().manual_seed((seed * 1_000_003 + step) % (2 ** 63))


def epoch_order(seed: int, epoch: int, n: int) -> torch.Tensor:
    return torch.randperm(n, generator=torch.Generator().manual_seed((seed * 7_919 + epoch + 1) % (2 ** 63)))


def batch_tensors(sketches: np.ndarray, targets: list[np.ndarray], idx: list[int], size: int, jitter: float,
                  rng: torch.Generator | None) -> tuple[torch.Tensor, torch.Tensor]:
    """NCHW float in [-1, 1]: the sketches, and the teacher renders of each style in `targets` stacked on
    the channel axis (3 per style); with jitter, all images get the same resize and crop."""
    a = torch.from_numpy(D.to_tensor_np(np.stack([sketches[i] for i in idx])))
    b = torch.cat([torch.from_numpy(D.to_tensor_np(np.stack([t[i] for i in idx]))) for t in targets], 1)
    load = int(round(size * jitter))
    if rng is None or load == size:
        return a, b
    ab = torch.cat([a, b], 1)
    # Bicubic like the original's PIL resize; clamp the overshoot back into range.
    ab = F.interpolate(ab, size=(load, load), mode="bicubic", align_corners=False).clamp_(-1, 1)
    out = torch.empty(len(idx), ab.shape[1], size, size)
    for k in range(len(idx)):
        y, x = (int(v) for v in torch.randint(0, load - size + 1, (2,), generator=rng))
        out[k] = ab[k, :, y:y + size, x:x + size]
    return out[:, :3].contiguous(), out[:, 3:].contiguous()


class AlignedData:
    """train.py's training split (--split, first --max-views) and validation split
    (--val-split, first --val-max; empty, with a warning, if absent) at --size, for every style of
    --style (targets and val_targets: one array per style, memory-mapped caches).
    Raises data.DataError if the training split cannot be read."""

    def __init__(self, args):
        self.styles = tuple(args.styles)
        views = D.list_views(args.data_dir, args.split, args.source_size, self.styles)
        if args.views is not None:
            views = D.select_views(views, args.views)
        if args.max_views is not None:
            if args.max_views < 1:
                raise D.DataError(f"--max-views must be at least 1, got {args.max_views}")
            views = views[: args.max_views]
        version = getattr(args, "sketch_version", None)
        load = dict(cache_dir=args.cache_dir, sketch_resize=args.sketch_resize, binary=args.bin, version=version,
                    progress=tqdm)
        self.sketches, self.targets = self._load(views, args.split, args, load)
        try:
            vviews = D.list_views(args.data_dir, args.val_split, args.source_size, self.styles)[: args.val_max]
            self.val_sketches, self.val_targets = self._load(vviews, args.val_split, args, load)
        except D.DataError as e:
            log.warning("no validation (%s)", e)
            vviews, self.val_sketches, self.val_targets = [], None, None
        self.views, self.val_views = views, vviews
        self.n = len(views)
        if vviews and {v.meta["structure"] for v in vviews} & {v.meta["structure"] for v in views}:
            log.warning("validation structures overlap the training structures: validation L1 is optimistic")
        self.batch_size, self.size, self.jitter, self.seed = args.batch_size, args.size, args.jitter, args.seed
        self.steps_per_epoch = max(1, self.n // args.batch_size)
        # What the checkpoints and the manifest record about the data.
        self.info = {"n_train": self.n, "n_val": len(vviews), "split": args.split, "val_split": args.val_split,
                     "source_size": args.source_size, "size": args.size, "sketch_version": D.fed_version(views, version),
                     "sketch_resize": args.sketch_resize if args.size != args.source_size else "none",
                     "data_dir": str(args.data_dir), "view_ids": D.id_ranges([v.id for v in views])}

    def _load(self, views, split, args, load) -> tuple[np.ndarray, list[np.ndarray]]:
        targets = []
        for style in self.styles:  # the sketch cache is shared by the styles: built once
            sketches, t = D.load_arrays(views, split, args.source_size, args.size, style, **load)
            targets.append(t)
        return sketches, targets

    def batch(self, step: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(sketches, teacher renders) of training step `step`, jittered, on the CPU."""
        epoch, pos = divmod(step, self.steps_per_epoch)
        order = epoch_order(self.seed, epoch, self.n)
        idx = [int(i) for i in order[pos * self.batch_size:(pos + 1) * self.batch_size]]
        return batch_tensors(self.sketches, self.targets, idx, self.size, self.jitter, step_rng(self.seed, step))

    def val_pair(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Validation view i as a batch of one, without jitter."""
        return batch_tensors(self.val_sketches, self.val_targets, [i], self.size, 1.0, None)
