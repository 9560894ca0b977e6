"""GPU time and samples passed per named pass."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass
from typing import Literal

import moderngl

Clock = Literal["gpu", "wall", "none"]


@dataclass(frozen=True)
class PassMeasurement:
    """What one pass cost: elapsed nanoseconds and samples that passed the depth test
    (None where the pass was measured without counting them)."""

    name: str
    gpu_ns: int
    samples: int | None


class PassQueries:
    """Measures named passes with GL_SAMPLES_PASSED and a clock.

    ``clock="gpu"`` uses GL_TIME_ELAPSED timer queries: exact on GPU drivers and free of
    stalls. Software rasterisers such as llvmpipe defer rasterisation to a later flush,
    so their timer queries attribute work to the wrong pass; ``clock="wall"`` instead
    finishes the pipeline around each pass and times it on the CPU's monotonic clock,
    which serialises the frame. ``clock="none"`` counts samples only (times are 0), for
    frames whose wall time must not be disturbed.
    Query objects are pooled per pass name and reused frame after frame.
    """

    def __init__(self, ctx: moderngl.Context, clock: Clock = "gpu") -> None:
        if clock not in ("gpu", "wall", "none"):
            raise ValueError(f"clock must be 'gpu', 'wall' or 'none', got {clock!r}")
        self._ctx = ctx
        self.clock = clock
        self._pool: dict[str, moderngl.Query | None] = {}
        self._counts_samples: dict[str, bool] = {}
        self._order: list[str] = []
        self._wall_ns: dict[str, int] = {}

    @contextmanager
    def measure(self, name: str, samples: bool = True) -> Iterator[None]:
        """Measure what the GL commands issued in the block cost, as pass ``name``.

        ``samples=False`` skips counting samples (the measurement reports None), for
        passes whose count nobody reads: a software rasteriser counts per fragment.
        """
        if name in self._order:
            raise ValueError(f"pass {name!r} measured twice in one frame")
        if name not in self._pool:
            timed = self.clock == "gpu"
            self._pool[name] = (
                self._ctx.query(samples=samples, time=timed) if samples or timed else None
            )
            self._counts_samples[name] = samples
        query = self._pool[name]
        self._order.append(name)
        if self.clock == "wall":
            self._ctx.finish()
            start = time.perf_counter_ns()
        with query if query is not None else nullcontext():
            yield
        if self.clock == "wall":
            self._ctx.finish()
            self._wall_ns[name] = time.perf_counter_ns() - start

    def _elapsed_ns(self, name: str) -> int:
        if self.clock == "wall":
            return self._wall_ns[name]
        return int(self._pool[name].elapsed) if self.clock == "gpu" else 0

    def _samples(self, name: str) -> int | None:
        return int(self._pool[name].samples) if self._counts_samples[name] else None

    def collect(self) -> tuple[PassMeasurement, ...]:
        """Results of the passes measured since the last collect, in submission order."""
        results = tuple(
            PassMeasurement(
                name,
                self._elapsed_ns(name),
                self._samples(name),
            )
            for name in self._order
        )
        self._order.clear()
        self._wall_ns.clear()
        return results


def measured(
    queries: PassQueries | None, name: str, samples: bool = True
) -> AbstractContextManager[None]:
    """``queries.measure(name, samples)``, or nothing for a caller measuring nothing."""
    return queries.measure(name, samples) if queries is not None else nullcontext()
