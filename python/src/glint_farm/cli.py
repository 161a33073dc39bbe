"""The `glint-farm` command: `glint-farm render` (Dask) and `glint-farm slurm`.

Exit status: 0 success, 2 bad scene or command line (glint's message is printed as is), 1 any
other failure.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from . import glint as g


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} is not a positive integer")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text} is not a positive number")
    return value


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", metavar="SCENE", help="scene file (TOML)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.png or OUT.exr")
    p.add_argument("--parts", type=_positive_int, metavar="K", help="parts per frame")
    p.add_argument("--frames", metavar="A..B", help="frames A..B-1 (or A..=B); #### in OUT")
    p.add_argument("--by", choices=["tiles", "samples", "auto"], help="how glint plan splits")
    p.add_argument("--width", type=_positive_int, metavar="W", help="override the scene's width")
    p.add_argument("--height", type=_positive_int, metavar="H", help="override the scene's height")
    p.add_argument("--spp", type=_positive_int, metavar="S", help="override the scene's spp")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def parser() -> argparse.ArgumentParser:
    """The argument parser of `glint-farm`."""
    top = argparse.ArgumentParser(
        prog="glint-farm", description="Render glint scenes on Dask or Slurm."
    )
    sub = top.add_subparsers(dest="command", required=True)

    r = sub.add_parser("render", help="render on a Dask cluster (no shared file system needed)")
    _common(r)
    where = r.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a running Dask scheduler")
    where.add_argument(
        "--local", type=_positive_int, metavar="N", help="start N local 1-thread workers"
    )
    r.add_argument("--timeout", type=_positive_float, metavar="S", help="seconds per part attempt")
    r.add_argument("--retries", type=int, default=2, metavar="R", help="retries per part (2)")

    s = sub.add_parser("slurm", help="submit to Slurm (shared file system)")
    _common(s)
    s.add_argument("--workdir", metavar="DIR", help="job folder on the shared file system")
    s.add_argument("--jobs-per-task", type=_positive_int, default=1, metavar="G")
    s.add_argument("--partition", metavar="P")
    s.add_argument("--time", dest="time_limit", metavar="T", help="Slurm time limit per task")
    s.add_argument("--cpus-per-task", type=_positive_int, metavar="C")
    s.add_argument("--max-running", type=_positive_int, metavar="M", help="array throttle %%M")
    s.add_argument(
        "--sbatch-arg", action="append", default=[], metavar="ARG", help="extra sbatch option"
    )
    s.add_argument("--wait", action="store_true", help="wait for the merge and report failures")
    return top


def _render(args) -> None:
    from .dask_farm import render

    report = render(
        args.scene,
        args.output,
        scheduler=args.scheduler,
        local=args.local,
        parts=args.parts,
        by=args.by,
        frames=args.frames,
        timeout=args.timeout,
        retries=args.retries,
        quiet=args.quiet,
        width=args.width,
        height=args.height,
        spp=args.spp,
    )
    if not args.quiet:
        for out in report.outputs:
            print(f"glint-farm: wrote {out}", file=sys.stderr)


def _slurm(args) -> None:
    from . import slurm

    workdir = args.workdir or str(
        Path(args.output).resolve().parent
        / f".glint-farm-{Path(args.scene).stem}-{time.time():.0f}"
    )
    sub = slurm.submit(
        args.scene,
        args.output,
        workdir,
        parts=args.parts or 1,
        by=args.by,
        frames=args.frames,
        jobs_per_task=args.jobs_per_task,
        partition=args.partition,
        time_limit=args.time_limit,
        cpus_per_task=args.cpus_per_task,
        max_running=args.max_running,
        sbatch_args=args.sbatch_arg,
        overrides={"width": args.width, "height": args.height, "spp": args.spp},
    )
    print(
        f"glint-farm: submitted array job {sub.array_job} ({sub.tasks} tasks) and merge job "
        f"{sub.merge_job}; job folder {sub.workdir}",
        file=sys.stderr,
    )
    if args.wait:
        slurm.wait(sub)
        if not args.quiet:
            for out in sub.outputs:
                print(f"glint-farm: wrote {out}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `glint-farm` console script; returns the exit status."""
    args = parser().parse_args(argv)
    try:
        if args.command == "render":
            _render(args)
        else:
            _slurm(args)
    except g.FarmError as err:
        print(err, file=sys.stderr)
        return err.exit_status
    except KeyboardInterrupt:
        print("glint-farm: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
