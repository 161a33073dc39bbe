"""Progress of a farm job on stderr: parts done of the total, an ETA, and per-worker throughput.

Throughput is in pixel-samples per second (one pixel sampled once), from the work each part
covers and the wall time glint took on the worker, so it compares machines of any speed.
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field

from tqdm import tqdm


def job_work(job: dict, plan: dict) -> int:
    """Pixel-samples a plan job renders: its crops' areas times their sample counts.

    Reads the job's `--crop`, `--sample-range` and `--piece` arguments; a missing one means the
    whole image or all samples, as in `glint render`.
    """
    width, height, spp = plan.get("width", 0), plan.get("height", 0), plan.get("spp", 0)

    def area(crop: str) -> int:
        if crop == "*":
            return width * height
        x0, y0, x1, y1 = (int(v) for v in crop.split(","))
        return max(0, x1 - x0) * max(0, y1 - y0)

    def samples(sample_range: str) -> int:
        if sample_range == "*":
            return spp
        a, b = sample_range.split("..")
        return max(0, int(b) - int(a))

    args = job.get("args", [])
    crop, sample_range, total, pieces = "*", "*", 0, False
    for flag, value in zip(args, args[1:], strict=False):
        if flag == "--crop":
            crop = value
        elif flag == "--sample-range":
            sample_range = value
        elif flag == "--piece":
            pieces = True
            window, rng, _ = value.split(":", 2)
            total += area(window) * samples(rng)
    if pieces:
        return total
    try:
        return area(crop) * samples(sample_range)
    except ValueError:
        return 0


@dataclass
class WorkerStats:
    """What one worker has done in this job."""

    parts: int = 0
    work: int = 0
    seconds: float = 0.0

    def rate(self) -> float:
        """Pixel-samples per second of glint time."""
        return self.work / self.seconds if self.seconds > 0 else 0.0


@dataclass
class Progress:
    """A tqdm bar over the parts; `quiet` keeps the statistics and shows nothing."""

    total: int
    quiet: bool = False
    workers: dict[str, WorkerStats] = field(default_factory=lambda: defaultdict(WorkerStats))
    started: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        self._bar = None
        if not self.quiet:
            self._bar = tqdm(
                total=self.total, unit="part", desc="glint-farm", file=sys.stderr, leave=True
            )

    def done(self, worker: str, work: int, seconds: float) -> None:
        """Record a finished part."""
        stats = self.workers[worker]
        stats.parts += 1
        stats.work += work
        stats.seconds += seconds
        if self._bar is not None:
            self._bar.set_postfix_str(self.throughput(), refresh=False)
            self._bar.update(1)

    def throughput(self) -> str:
        """Per-worker parts and Msamples/s, for example `127.0.0.1:4001 3p 2.1M/s`."""
        return ", ".join(
            f"{name.removeprefix('tcp://')} {s.parts}p {s.rate() / 1e6:.2f}M/s"
            for name, s in sorted(self.workers.items())
        )

    def note(self, message: str) -> None:
        """Print a line without breaking the bar (always shown: warnings matter even when quiet)."""
        if self._bar is not None:
            self._bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr)

    def close(self) -> None:
        """Finish the bar and print the per-worker summary."""
        if self._bar is not None:
            self._bar.close()
            elapsed = time.monotonic() - self.started
            print(f"glint-farm: {self.total} parts in {elapsed:.1f} s", file=sys.stderr)
            for name, s in sorted(self.workers.items()):
                print(
                    f"  {name}: {s.parts} parts, {s.seconds:.1f} s of glint, "
                    f"{s.rate() / 1e6:.2f} Msamples/s",
                    file=sys.stderr,
                )
