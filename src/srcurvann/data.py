"""Streaming the shard set: :class:`ShardDataset`, a webdataset pipeline behind a torch
``IterableDataset``, used by training and evaluation.

Each item is a dict of tensors: ``image`` (C,H,W) float in [0, 1] (the target), ``input``
(C,H,W) (what the network is shown), ``mask`` (1,H,W) float, 1 = hole, ``valid`` (1,H,W) float,
1 = inside the patch, plus ``key`` and the sample's ``meta`` dict.

Three shard formats (``stats.json``'s ``format``): ``patches`` (the augment stage: one rainbow
``curv.png`` that is both input and target), ``pairs`` (the roi_pairs stage: 16-bit ``t``
images ``input.png`` and ``target.png``) and ``offsets`` (the roi_pairs stage with
``roi_pairs.target: offset``: the scale-free curvature ``input.png`` and the truth's offset over
the ROI's length, ``offset.npy`` float32, read in the ``scalar`` encoding only). ``encoding`` says what the network reads: ``rainbow``
gives (3,H,W) RGB, ``scalar`` (1,H,W) ``t``; each format is converted to either (``t`` colored
through the rainbow LUT, or RGB decoded to ``t``). A scalar network sees the fill's curvature
in the hole; patch shards have no fill, so their scalar input reads flat there (``t = 0.5``).
Pairs are stored once per hole, so the loader applies one of the 8 dihedral transforms per
sample, drawn from the shuffle's seeded stream.

- **Splitting**: shards are dealt to the DDP ranks (``torch.distributed`` when initialized) times
  DataLoader workers, ``shards[i::n]``, so every sample is read once per epoch (with fewer shards
  than consumers, samples are dealt instead).
- **Determinism**: for a given ``seed`` and epoch (``set_epoch``) the shard order and the shuffle
  buffer's draws are fixed, so a DataLoader with a fixed worker count yields the same sequence.
- **Integrity**: every sample must have its four members, and every shard must hold the number of
  samples ``stats.json`` records for it. A corrupt or truncated shard raises
  :class:`CorruptShardError` naming it; with ``skip_corrupt`` it is skipped with a warning
  instead (its samples already yielded stay yielded: shards are streamed).
"""
from __future__ import annotations

import io
import json
import random
import tarfile
import warnings
from pathlib import Path

import numpy as np

from srcurvann.core.seeding import stable_unit

FORMATS = {"patches": ("curv.png", "mask.png", "valid.png", "json"),
           "pairs": ("input.png", "target.png", "mask.png", "valid.png", "json"),
           "offsets": ("input.png", "offset.npy", "mask.png", "valid.png", "json")}
PAIRED = ("pairs", "offsets")            # one shard per model, one sample per hole
MEMBERS = FORMATS["patches"]
ENCODINGS = ("rainbow", "scalar")


class CorruptShardError(RuntimeError):
    """A shard that cannot be read completely; the message names the file and the reason."""

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: corrupt shard: {reason}")


def read_stats(root) -> dict:
    path = Path(root) / "stats.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no stats.json; is {root} the output of the augment stage?")
    return json.loads(path.read_text())


def fold_models(path, fold: int) -> frozenset:
    """The model names of cross-validation fold ``fold`` in a folds table (the folds stage's
    CSV: ``name``, ``group``, ``fold``, ``split``).

    Raises
    ------
    ValueError
        When the table has no model in that fold (a wrong ``folds.hold_out``, or a table made
        with fewer folds).
    """
    import csv

    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = frozenset(r["name"] for r in rows if int(r["fold"]) == int(fold))
    if not names:
        folds = sorted({int(r["fold"]) for r in rows})
        raise ValueError(f"{path}: no model in fold {fold} (folds {folds})")
    return names


def training_exclusion(path, fold: int, fraction: float = 1.0, seed: int = 0) -> frozenset:
    """The models a cross-validation training of fold ``fold`` must not read: the fold's own,
    and, for a learning curve, all but a share ``fraction`` of the other folds' train-split
    models (their val-split models stay, so every point of a curve is validated alike).

    The share kept is the first ``round(fraction * n)`` (at least one) of the ``n`` train-split
    models in one permutation drawn with ``seed`` over their sorted names, so the draws are
    nested: the models of a smaller share are among those of every larger one, and a curve's
    points differ only in the meshes added.

    Raises
    ------
    ValueError
        When ``fraction`` is not in (0, 1], or the fold has no model (:func:`fold_models`).
    """
    import csv

    import numpy as np

    if not 0.0 < float(fraction) <= 1.0:
        raise ValueError(f"folds.train_fraction must be in (0, 1] (got {fraction})")
    held = fold_models(path, fold)
    if float(fraction) == 1.0:
        return held
    with open(path, newline="") as fh:
        others = sorted({r["name"] for r in csv.DictReader(fh) if r["split"] == "train"} - held)
    order = np.random.default_rng(seed).permutation(len(others))
    keep = max(1, int(round(float(fraction) * len(others))))
    return held | frozenset(others[i] for i in order[keep:])


def shard_model(split: str, shard: str) -> str:
    """The model of one shard file ``SPLIT-NAME.tar`` (shards are split by model)."""
    return shard[len(split) + 1:].removesuffix(".tar")


def _decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        im.load()
        return np.asarray(im)


def iter_shard(path, expected: int | None = None, members=MEMBERS):
    """Yield ``(key, {suffix: bytes})`` samples of one tar, checking completeness."""
    from webdataset import tariterators

    n = 0
    try:
        with open(path, "rb") as fh:
            files = ({**f, "__url__": str(path)} for f in tariterators.tar_file_iterator(fh))
            for sample in tariterators.group_by_keys(files):
                missing = [m for m in members if m not in sample]
                if missing:
                    raise CorruptShardError(path, f"sample {sample.get('__key__')} lacks {missing}")
                n += 1
                yield sample["__key__"], sample
    except CorruptShardError:
        raise
    except (tarfile.TarError, OSError, EOFError, ValueError) as exc:
        raise CorruptShardError(path, f"{type(exc).__name__}: {exc} (after {n} samples)") from exc
    if expected is not None and n != expected:
        raise CorruptShardError(path, f"{n} samples read, stats.json records {expected} (truncated?)")


def _encoded(arr, encoding: str) -> np.ndarray:
    """A decoded PNG (RGB uint8 rainbow, or 16-bit ``t``) as (C,H,W) float32 in ``encoding``."""
    from srcurvann.images.colormap import color_to_t, t_to_color
    from srcurvann.images.render import T_SCALE

    if arr.dtype == np.uint16 or arr.ndim == 2:
        t = arr.astype(np.float64) / T_SCALE
        if encoding == "scalar":
            return t[None].astype(np.float32)
        rgb = t_to_color(t)
    else:
        if encoding == "scalar":
            return color_to_t(arr)[None].astype(np.float32)
        rgb = arr
    return np.ascontiguousarray(rgb.transpose(2, 0, 1)).astype(np.float32) / 255.0


def dihedral(a, k: int):
    """The ``k``-th (0..7) of the 8 rotations and flips, on the last two axes of ``a``."""
    a = np.rot90(a, k % 4, axes=(-2, -1))
    return np.ascontiguousarray(a[..., ::-1] if k >= 4 else a)


def to_tensors(key: str, sample: dict, encoding: str = "rainbow", flip: int = 0) -> dict:
    """Decode one raw sample into the tensors described in the module notes (``flip``: the
    dihedral transform applied to every member)."""
    import torch

    if encoding not in ENCODINGS:
        raise ValueError(f"unknown encoding '{encoding}' (expected one of {ENCODINGS})")
    pairs = "target.png" in sample or "offset.npy" in sample
    if "offset.npy" in sample:
        if encoding != "scalar":
            raise ValueError(f"{key}: offset samples are read in the scalar encoding only")
        target = np.load(io.BytesIO(sample["offset.npy"]), allow_pickle=False)
        target = np.asarray(target, np.float32)[None]
    else:
        target = _encoded(_decode_png(sample["target.png" if pairs else "curv.png"]), encoding)
    mask = (_decode_png(sample["mask.png"]) > 127)[None].astype(np.float32)
    if pairs:
        inp = _encoded(_decode_png(sample["input.png"]), encoding)
    elif encoding == "scalar":           # no fill here: the hole reads flat (t = 0.5, H = 0)
        inp = np.where(mask > 0, np.float32(0.5), target)
    else:                                # rainbow networks hide the hole themselves
        inp = target
    valid = (_decode_png(sample["valid.png"]) > 127)[None].astype(np.float32)
    target, inp, mask, valid = (dihedral(a, flip) for a in (target, inp, mask, valid))
    return {
        "image": torch.from_numpy(target),
        "input": torch.from_numpy(inp),
        "mask": torch.from_numpy(mask),
        "valid": torch.from_numpy(valid),
        "key": key,
        "meta": json.loads(sample["json"]),
    }


def _rank_world():
    import torch.distributed as dist

    if dist.is_available() and dist.is_initialized():
        return dist.get_rank(), dist.get_world_size()
    return 0, 1


try:
    from torch.utils.data import IterableDataset as _Base
except ImportError:  # the data stages run without torch; only the loader needs it
    _Base = object


def _keep_probabilities(name: str, weights: dict) -> dict | None:
    """``{key: weight / max(weights)}``, or None for no weights (every sample kept)."""
    if not weights:
        return None
    w = {k: float(x) for k, x in weights.items()}
    if min(w.values()) < 0 or max(w.values()) <= 0:
        raise ValueError(f"{name} {list(weights.values())}: need non-negative weights, one "
                         "positive")
    return {k: x / max(w.values()) for k, x in w.items()}


class ShardDataset(_Base):
    """The samples of one split of a shard set (see module notes).

    Parameters
    ----------
    root : path-like
        The augment output (``stats.json`` and ``SPLIT-*.tar``).
    split : str
    shuffle_buffer : int
        0 reads in shard order; otherwise a reservoir of this many samples.
    seed : int
    skip_corrupt : bool
        Skip (with a warning) instead of raising on a corrupt shard.
    encoding : {"rainbow", "scalar"}
        What the network reads (module notes).
    hole_set_weights : sequence of float, optional
        Pair shards only: a pair of ``roi_pairs`` hole set ``k`` is kept with probability
        ``w[k] / max(w)``, the draw a function of ``(seed, epoch, key)`` (a resumed run sees the
        same stream). Dozens of small holes per perforation outnumber the five large ones
        several times over; this restores the balance a repair benchmark asks for.
    resolution_weights : sequence of (ratio, weight), optional
        Pair shards only, the same for the ``roi_pairs`` resolution variants: a pair of face-count
        ratio ``ratio`` is kept with probability ``weight / max(weights)`` (a ratio not listed:
        1); multiplied with the hole set's.
    exclude : collection of str, optional
        Pair shards only (one shard per model): models whose shards are left out
        (:func:`fold_models`: a cross-validation run never sees the fold it is scored on).
    """

    def __init__(self, root, split: str, *, shuffle_buffer: int = 0, seed: int = 0,
                 skip_corrupt: bool = False, encoding: str = "rainbow", hole_set_weights=None,
                 resolution_weights=None, exclude=()):
        self.root = Path(root)
        stats = read_stats(self.root)
        self.format = stats.get("format", "patches")
        if self.format not in FORMATS:
            raise ValueError(f"{self.root}: unknown shard format '{self.format}'")
        if encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding '{encoding}' (expected one of {ENCODINGS})")
        if self.format == "offsets" and encoding != "scalar":
            raise ValueError(f"{self.root}: offset shards are read by scalar networks only "
                             f"(encoding '{encoding}')")
        self.encoding = encoding
        if split not in stats["splits"]:
            raise KeyError(f"{self.root}: no split '{split}' (has {sorted(stats['splits'])})")
        exclude = set(exclude)
        if exclude and self.format not in PAIRED:
            raise ValueError(f"{self.root}: excluding models needs pair shards (one per model); "
                             f"these are '{self.format}' shards")
        self.shards = {k: v for k, v in sorted(stats["splits"][split]["shards"].items())
                       if shard_model(split, k) not in exclude}
        self.split, self.shuffle_buffer, self.seed = split, shuffle_buffer, seed
        self.skip_corrupt = skip_corrupt
        self.epoch = 0
        self.keep = _keep_probabilities(
            "hole_set_weights", dict(enumerate(hole_set_weights or [])))
        self.keep_res = _keep_probabilities(
            "resolution_weights", {float(r): x for r, x in resolution_weights or []})

    def __len__(self):
        return sum(self.shards.values())

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def _my_shards(self):
        """This consumer's shards and sample stride: ``(names, stride, offset, who)``.

        Shards are dealt ``shards[i::n]`` over the ``n`` = ranks x workers consumers; with fewer
        shards than consumers every consumer reads all shards and keeps every ``n``-th sample
        instead, so no rank ever runs dry.
        """
        import torch.utils.data as tud

        names = list(self.shards)
        random.Random(f"{self.seed}:{self.epoch}:shards").shuffle(names)
        rank, world = _rank_world()
        info = tud.get_worker_info()
        wid, nw = (0, 1) if info is None else (info.id, info.num_workers)
        n, me = world * nw, rank * nw + wid
        who = f"{rank}:{wid}"
        if len(names) >= n:
            return names[me::n], 1, 0, who
        return names, n, me, who

    def _kept(self, key: str, sample: dict) -> bool:
        if (self.keep is None and self.keep_res is None) or self.format not in PAIRED:
            return True
        meta = json.loads(sample["json"])
        p = (self.keep or {}).get(meta.get("hole_set", 0), 1.0) * \
            (self.keep_res or {}).get(float(meta.get("resolution", 1.0)), 1.0)
        return p >= 1.0 or stable_unit(self.seed, f"{self.epoch}:{key}") < p

    def _raw(self, names, stride=1, offset=0):
        i = 0
        for name in names:
            try:
                for item in iter_shard(self.root / name, self.shards[name], FORMATS[self.format]):
                    if i % stride == offset and self._kept(*item):
                        yield item
                    i += 1
            except CorruptShardError as exc:
                if not self.skip_corrupt:
                    raise
                warnings.warn(f"skipping {exc}", RuntimeWarning, stacklevel=2)

    def __iter__(self):
        names, stride, offset, who = self._my_shards()
        raw = self._raw(names, stride, offset)
        if self.shuffle_buffer > 1:
            raw = _shuffle(raw, self.shuffle_buffer, random.Random(f"{self.seed}:{self.epoch}:{who}"))
        flips = random.Random(f"{self.seed}:{self.epoch}:{who}:dihedral")
        for key, sample in raw:
            flip = flips.randrange(8) if self.format in PAIRED and self.shuffle_buffer > 1 else 0
            yield to_tensors(key, sample, self.encoding, flip)


def _shuffle(it, size: int, rng: random.Random):
    """Reservoir shuffle: fill ``size`` items, then emit a random one per new item."""
    buf = []
    for x in it:
        if len(buf) < size:
            buf.append(x)
            continue
        i = rng.randrange(size)
        buf[i], x = x, buf[i]
        yield x
    rng.shuffle(buf)
    yield from buf


def collate(batch):
    """Stack tensors, keep keys and meta as lists (for ``DataLoader(collate_fn=collate)``)."""
    import torch

    return {"image": torch.stack([b["image"] for b in batch]),
            "input": torch.stack([b["input"] for b in batch]),
            "mask": torch.stack([b["mask"] for b in batch]),
            "valid": torch.stack([b["valid"] for b in batch]),
            "key": [b["key"] for b in batch], "meta": [b["meta"] for b in batch]}
