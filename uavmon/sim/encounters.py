"""Direct observations: animals within r of the UAV (horizontal distance), per round.

Both the UAV's path and each animal's track are piecewise linear in time (animals between
their fixes; an animal is absent before its first fix and after its last). At the sample
instants (the end of every round, t_k = k·round for k = 1..N) each animal within r counts
once. Two numbers:
- `rounds`: the sum over rounds of the animals within r (the paper's "times encountered");
- `episodes`: maximal runs of consecutive rounds with the same animal within r.

Vectorised without the animals × rounds matrix (1,000 animals over 90 days would not fit).
The samples are cut into blocks of B; `EncounterIndex` holds, per (animal, block), a
bounding box of the animal's positions at those samples (from the positions at the
block's first and last sample and the fixes in between, so it can only be too large).
It depends on the tracks alone and is built once per scenario. Per flight only the UAV's
box per block is computed; pairs whose boxes come within r are checked sample by sample.
The filter cannot miss an encounter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavmon.model.tracks import Tracks

MAX_ENTRIES = 8_000_000  # (animal, block) boxes an index may hold; sets the block length
BOX_MARGIN_M = 1.0  # boxes are stored as float32; this covers their rounding


@dataclass(frozen=True)
class Encounters:
    rounds: int  # Σ over rounds of animals within r
    episodes: int  # runs of consecutive rounds with one animal within r


class EncounterIndex:
    """Per (animal, block of samples) boxes of where the animal can be; tracks-only."""

    def __init__(self, tracks: Tracks, sample_t_s: np.ndarray, block: int | None = None) -> None:
        """`block`: samples per block, a power of two (default: 8, doubled until the index
        holds at most MAX_ENTRIES boxes)."""
        self.tracks = tracks
        self.samples = np.asarray(sample_t_s, dtype=float)
        n, n_animals = len(self.samples), tracks.n_animals
        if block is None:
            block = 8
            while n_animals * n / block > MAX_ENTRIES:
                block *= 2
        if block < 1 or block & (block - 1):
            raise ValueError(f"block must be a power of two, got {block}")
        self.block = block
        self._slices = tracks.animal_slices()
        entries = [self._animal_entries(a, sl) for a, sl in enumerate(self._slices)]
        kept = [e for e in entries if e is not None]
        if kept:
            cols = [np.concatenate(c) for c in zip(*kept, strict=True)]
        else:
            cols = [np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int64)] + [np.zeros(0, np.float32)] * 4
        self.animal, self.block_id, self.x0, self.x1, self.y0, self.y1 = cols
        self.sample_lo = np.array([self._sample_range(sl)[0] for sl in self._slices], dtype=np.int64)
        self.sample_hi = np.array([self._sample_range(sl)[1] for sl in self._slices], dtype=np.int64)

    def matches(self, sample_t_s: np.ndarray) -> bool:
        s = np.asarray(sample_t_s, dtype=float)
        if len(s) != len(self.samples):
            return False
        return len(s) == 0 or (s[0] == self.samples[0] and s[-1] == self.samples[-1])

    def _sample_range(self, sl: slice) -> tuple[int, int]:
        """Samples at which the animal is in the network: within [first fix, last fix]."""
        t = self.tracks.t_s[sl]
        if len(t) == 0:
            return 0, 0
        return (int(np.searchsorted(self.samples, t[0], side="left")),
                int(np.searchsorted(self.samples, t[-1], side="right")))

    def _animal_entries(self, a: int, sl: slice) -> tuple[np.ndarray, ...] | None:
        lo, hi = self._sample_range(sl)
        if hi <= lo:
            return None
        B = self.block
        t, x, y = self.tracks.t_s[sl], self.tracks.x_m[sl], self.tracks.y_m[sl]
        blocks = np.arange(lo // B, (hi - 1) // B + 1)
        first = np.maximum(blocks * B, lo)
        last = np.minimum((blocks + 1) * B, hi) - 1
        # Points whose box covers the animal's samples in a block: its position at the
        # block's first and last sample, and every fix in between (a fix belongs to the
        # block of the last sample before it, clamped to the animal's blocks).
        k_fix = np.searchsorted(self.samples, t, side="right") - 1
        fix_block = np.clip(k_fix, lo, hi - 1) // B - blocks[0]
        ends = np.concatenate([first, last])
        px = np.concatenate([np.interp(self.samples[ends], t, x), x])
        py = np.concatenate([np.interp(self.samples[ends], t, y), y])
        owner = np.concatenate([np.arange(len(blocks)), np.arange(len(blocks)), fix_block])
        order = np.argsort(owner, kind="stable")
        owner, px, py = owner[order], px[order], py[order]
        starts = np.searchsorted(owner, np.arange(len(blocks)))
        return (np.full(len(blocks), a, dtype=np.int32), blocks,
                (np.minimum.reduceat(px, starts) - BOX_MARGIN_M).astype(np.float32),
                (np.maximum.reduceat(px, starts) + BOX_MARGIN_M).astype(np.float32),
                (np.minimum.reduceat(py, starts) - BOX_MARGIN_M).astype(np.float32),
                (np.maximum.reduceat(py, starts) + BOX_MARGIN_M).astype(np.float32))

    def count(self, path_t_s: np.ndarray, path_x_m: np.ndarray, path_y_m: np.ndarray,
              radius_m: float) -> Encounters:
        """Encounters along the UAV's time-stamped path (linear between points, held at its ends)."""
        path_t_s = np.asarray(path_t_s, dtype=float)
        if len(path_t_s) == 0 or len(self.samples) == 0 or len(self.animal) == 0:
            return Encounters(0, 0)
        if np.any(np.diff(path_t_s) < 0):
            raise ValueError("UAV path times must not decrease")
        path = (path_t_s, np.asarray(path_x_m, dtype=float), np.asarray(path_y_m, dtype=float))
        ux = np.interp(self.samples, path_t_s, path[1])
        uy = np.interp(self.samples, path_t_s, path[2])
        bx0, bx1, by0, by1 = _block_boxes(ux, uy, path, self.samples, self.block)
        b = self.block_id
        near = np.flatnonzero((self.x0 <= bx1[b] + radius_m) & (self.x1 >= bx0[b] - radius_m)
                              & (self.y0 <= by1[b] + radius_m) & (self.y1 >= by0[b] - radius_m))
        found_animal, found_k = [], []
        # Entries are grouped by animal, so each animal's candidates are one run of `near`.
        near_animal = self.animal[near]
        bounds = np.flatnonzero(np.diff(near_animal)) + 1
        for cand in np.split(near, bounds) if len(near) else []:
            a = int(self.animal[cand[0]])
            k = self._samples_of(a, self.block_id[cand])
            sl = self._slices[a]
            t = self.tracks.t_s[sl]
            ax = np.interp(self.samples[k], t, self.tracks.x_m[sl])
            ay = np.interp(self.samples[k], t, self.tracks.y_m[sl])
            hit = k[np.hypot(ax - ux[k], ay - uy[k]) <= radius_m]
            found_animal.append(np.full(len(hit), a, dtype=np.int64))
            found_k.append(hit)
        if not found_k:
            return Encounters(0, 0)
        return _tally(np.concatenate(found_animal), np.concatenate(found_k))

    def _samples_of(self, a: int, blocks: np.ndarray) -> np.ndarray:
        """The animal's sample indices in the given (sorted) blocks."""
        B = self.block
        first = np.maximum(blocks * B, self.sample_lo[a])
        stop = np.minimum((blocks + 1) * B, self.sample_hi[a])
        counts = stop - first
        return np.repeat(first, counts) + _ranks(counts)


def _block_boxes(ux: np.ndarray, uy: np.ndarray, path: tuple[np.ndarray, ...], samples: np.ndarray,
                 block: int) -> tuple[np.ndarray, ...]:
    """Bounding box of the UAV's samples in each block: its positions at the block's first
    and last sample and every path point in between (the path is straight between them)."""
    n = len(ux)
    first = np.arange(0, n, block)
    last = np.minimum(first + block, n) - 1
    boxes = (np.minimum(ux[first], ux[last]), np.maximum(ux[first], ux[last]),
             np.minimum(uy[first], uy[last]), np.maximum(uy[first], uy[last]))
    path_t, path_x, path_y = path
    owner = np.clip(np.searchsorted(samples, path_t, side="right") - 1, 0, n - 1) // block
    np.minimum.at(boxes[0], owner, path_x)
    np.maximum.at(boxes[1], owner, path_x)
    np.minimum.at(boxes[2], owner, path_y)
    np.maximum.at(boxes[3], owner, path_y)
    return boxes


def _ranks(counts: np.ndarray) -> np.ndarray:
    """0, 1, .., c-1 for each count c, concatenated."""
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


def _tally(animal: np.ndarray, k: np.ndarray) -> Encounters:
    """Per-round count and episodes from (animal, sample index) hits (each pair once)."""
    if len(animal) == 0:
        return Encounters(0, 0)
    order = np.lexsort((k, animal))
    animal, k = animal[order], k[order]
    starts = np.ones(len(animal), dtype=bool)
    starts[1:] = (animal[1:] != animal[:-1]) | (k[1:] != k[:-1] + 1)
    return Encounters(len(animal), int(starts.sum()))


def count_encounters(path_t_s: np.ndarray, path_x_m: np.ndarray, path_y_m: np.ndarray,
                     tracks: Tracks, sample_t_s: np.ndarray, radius_m: float,
                     index: EncounterIndex | None = None) -> Encounters:
    """Encounters at the sorted sample instants; pass a prebuilt `index` to reuse it."""
    if index is None or not index.matches(sample_t_s) or index.tracks is not tracks:
        index = EncounterIndex(tracks, sample_t_s)
    return index.count(path_t_s, path_x_m, path_y_m, radius_m)
