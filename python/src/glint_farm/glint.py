"""Running the `glint` program: finding it, its version, `glint plan` and `glint merge`.

The splitting logic lives in `glint plan` only; this module never computes crops or sample ranges
itself. glint's exit statuses are part of the contract: 0 ok, 2 bad scene / bad command line /
refused input (never worth retrying), 1 runtime failure.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

#: Exit status glint uses for a bad scene, a bad command line or refused input.
EXIT_BAD_INPUT = 2


class FarmError(Exception):
    """Base class of every error glint-farm reports to its user."""

    #: Exit status of `glint-farm` when this error ends it.
    exit_status = 1


class SceneError(FarmError):
    """glint refused the scene or its arguments (exit status 2): retrying cannot help.

    The message is glint's own error text.
    """

    exit_status = 2


class GlintFailed(FarmError):
    """glint failed at run time (exit status 1, a signal, or it could not be started)."""


class VersionMismatch(FarmError):
    """A worker's glint version differs from the client's, so its parts could not merge."""


class PartTimeout(FarmError):
    """A part ran longer than the allowed time on every attempt."""


def find_glint(glint_bin: str | os.PathLike[str] | None = None) -> str:
    """Return the glint program to run: `glint_bin`, else `$GLINT_BIN`, else `glint` on PATH.

    Raises `FarmError` naming where it looked when none is found.
    """
    candidate = glint_bin or os.environ.get("GLINT_BIN")
    if candidate:
        path = Path(candidate)
        if path.is_file() and os.access(path, os.X_OK):
            return str(path.resolve())
        found = shutil.which(str(candidate))
        if found:
            return found
        source = "glint_bin" if glint_bin else "GLINT_BIN"
        raise FarmError(f"glint-farm: {source}={candidate!s} is not an executable file")
    found = shutil.which("glint")
    if not found:
        raise FarmError("glint-farm: glint not found: set GLINT_BIN or put glint on PATH")
    return found


def glint_error_text(stderr: bytes | str, status: int) -> str:
    """glint's own error message from its stderr, or a description of the exit status."""
    text = stderr.decode("utf-8", "replace") if isinstance(stderr, bytes) else stderr
    text = text.strip()
    if text:
        lines = [line for line in text.splitlines() if line.startswith("glint: error:")]
        return "\n".join(lines) if lines else text
    if status < 0:
        return f"glint was killed by signal {-status}"
    return f"glint exited with status {status} and printed nothing"


def version(glint: str) -> str:
    """The version string glint prints for `--version` (for example `glint 0.1.0`)."""
    try:
        proc = subprocess.run(
            [glint, "--version"], capture_output=True, timeout=60, stdin=subprocess.DEVNULL
        )
    except OSError as err:
        raise GlintFailed(f"glint-farm: cannot run {glint}: {err}") from err
    if proc.returncode != 0:
        message = glint_error_text(proc.stderr, proc.returncode)
        raise GlintFailed(f"glint-farm: {glint} --version failed: {message}")
    return proc.stdout.decode("utf-8", "replace").strip()


def run_checked(glint: str, args: Sequence[str], cwd: str | os.PathLike[str]) -> bytes:
    """Run `glint ARGS` in `cwd` and return its stdout.

    Raises `SceneError` for exit status 2 and `GlintFailed` otherwise, both with glint's message.
    """
    try:
        proc = subprocess.run(
            [glint, *args], cwd=cwd, capture_output=True, stdin=subprocess.DEVNULL
        )
    except OSError as err:
        raise GlintFailed(f"glint-farm: cannot run {glint}: {err}") from err
    if proc.returncode == EXIT_BAD_INPUT:
        raise SceneError(glint_error_text(proc.stderr, proc.returncode))
    if proc.returncode != 0:
        raise GlintFailed(glint_error_text(proc.stderr, proc.returncode))
    return proc.stdout


def plan(
    glint: str,
    scene: str | os.PathLike[str],
    parts: int,
    *,
    by: str | None = None,
    frames: str | None = None,
    absolute: bool = False,
    overrides: dict[str, int] | None = None,
) -> dict:
    """Run `glint plan` on `scene` and return its JSON.

    glint runs in the scene's folder and is given the scene's file name (or, with `absolute`, its
    absolute path), so the jobs' arguments work in any folder laid out like the scene's. A bad
    scene raises `SceneError` with glint's message before any part is started.
    """
    scene_path = Path(scene).resolve()
    if not scene_path.is_file():
        raise SceneError(f"glint-farm: error: {scene}: no such scene file")
    args = ["plan", str(scene_path) if absolute else scene_path.name, "--parts", str(parts)]
    if by:
        args += ["--by", by]
    if frames:
        args += ["--frames", frames]
    for key, value in (overrides or {}).items():
        if value is not None:
            args += [f"--{key}", str(value)]
    out = run_checked(glint, args, cwd=scene_path.parent)
    try:
        result = json.loads(out)
    except ValueError as err:
        raise GlintFailed(f"glint-farm: glint plan printed invalid JSON: {err}") from err
    for key in ("jobs", "merges", "inputs"):
        if key not in result:
            raise GlintFailed(f"glint-farm: glint plan's JSON has no {key!r}")
    return result


def merge(
    glint: str, parts: Sequence[str | os.PathLike[str]], output: str | os.PathLike[str]
) -> None:
    """Run `glint merge PARTS -o OUTPUT`; glint writes OUTPUT atomically (temporary + rename)."""
    out = Path(output).resolve()
    # `out/shot_####.png`: the frames' folder may not exist yet (as the Slurm merge task does)
    out.parent.mkdir(parents=True, exist_ok=True)
    run_checked(glint, ["merge", *map(str, parts), "-o", str(out)], cwd=out.parent)


def frame_output(output: str, frame: int | None, frame_count: int) -> str:
    """The output file of `frame`: each run of `#` in the file name becomes the zero-padded number.

    `out/shot_####.png` with frame 7 gives `out/shot_0007.png`. Several frames need a `#` in the
    name, or they would overwrite each other.
    """
    head, name = os.path.split(output)
    if "#" not in name:
        if frame is not None and frame_count > 1:
            raise SceneError(
                f"glint-farm: error: -o {output}: several frames need #### in the file name "
                "(for example shot_####.png)"
            )
        return output
    if frame is None:
        raise SceneError(f"glint-farm: error: -o {output}: #### needs --frames")
    start = name.index("#")
    end = start
    while end < len(name) and name[end] == "#":
        end += 1
    return os.path.join(head, f"{name[:start]}{frame:0{end - start}d}{name[end:]}")
