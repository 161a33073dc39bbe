"""The scene and every file it reads, as content-addressed bytes, and their layout on a worker.

No shared file system is assumed: the client reads each input once, names it by its sha256, and a
worker keeps one copy per hash in its cache folder (`$GLINT_FARM_CACHE`, else
`<tmp>/glint-farm-cache`). A part runs in a fresh folder where each input is linked (or copied)
from the cache under its relative path, so `../assets/bunny.ply` next to `scenes/bunny.toml` works
exactly as on the client.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from .glint import SceneError


def sha256(data: bytes) -> str:
    """Hex sha256 of `data`: the name of a blob in the cache and in Dask."""
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class Bundle:
    """The inputs of a render, laid out relative to a common root folder.

    `files` maps each input's path (POSIX, relative to the root) to its sha256; `blobs` maps each
    sha256 to its bytes (one entry per distinct content); `workdir` is the scene's folder relative
    to the root: glint runs there.
    """

    files: dict[str, str]
    blobs: dict[str, bytes] = field(repr=False)
    workdir: str

    def manifest(self) -> tuple[tuple[str, str], ...]:
        """The layout as a sorted tuple of (relative path, sha256): small, hashable, picklable."""
        return tuple(sorted(self.files.items()))

    def total_bytes(self) -> int:
        """Bytes of distinct content (what goes to a worker at most once per job)."""
        return sum(len(b) for b in self.blobs.values())


def collect(scene: str | os.PathLike[str], inputs: list[str]) -> Bundle:
    """Read `inputs` (paths relative to the scene's folder, as `glint plan` lists them).

    The root is the deepest folder holding every input, so inputs outside the scene's folder keep
    their relative position. A missing input is a `SceneError` naming it.
    """
    scene_dir = Path(scene).resolve().parent
    absolute: list[Path] = []
    for rel in inputs:
        path = Path(rel)
        if path.is_absolute():
            raise SceneError(
                f"glint-farm: error: {scene}: input {rel} is an absolute path; without a shared "
                "file system it must be relative to the scene's folder"
            )
        full = (scene_dir / path).resolve()
        if not full.is_file():
            raise SceneError(f"glint-farm: error: {rel}: input file not found (from {scene})")
        absolute.append(full)
    root = Path(os.path.commonpath([str(scene_dir), *map(str, absolute)]))
    files: dict[str, str] = {}
    blobs: dict[str, bytes] = {}
    for full in absolute:
        data = full.read_bytes()
        digest = sha256(data)
        blobs[digest] = data
        files[full.relative_to(root).as_posix()] = digest
    workdir = scene_dir.relative_to(root).as_posix()
    return Bundle(files=files, blobs=blobs, workdir=workdir)


def cache_dir() -> Path:
    """This machine's blob cache folder (created when missing)."""
    base = os.environ.get("GLINT_FARM_CACHE") or os.path.join(
        tempfile.gettempdir(), "glint-farm-cache"
    )
    path = Path(base)
    path.mkdir(parents=True, exist_ok=True)
    return path


def cached(digest: str, cache: Path | None = None) -> Path | None:
    """The cache file of `digest` if present and intact (its content re-hashed), else None."""
    path = (cache or cache_dir()) / digest
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if sha256(data) != digest:
        path.unlink(missing_ok=True)
        return None
    return path


def store(digest: str, data: bytes, cache: Path | None = None) -> Path:
    """Put `data` in the cache under `digest` (atomically, once) and return its path.

    Bytes whose sha256 is not `digest` are refused with `ValueError`, so a damaged transfer can
    never poison the cache.
    """
    cache = cache or cache_dir()
    path = cache / digest
    # Entries are only ever created by an atomic rename, so a file of the right size is whole.
    if path.is_file() and path.stat().st_size == len(data):
        return path
    if sha256(data) != digest:
        raise ValueError(f"blob {digest[:12]} does not match its content")
    cache.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=cache, prefix=f".{digest[:12]}.")
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def lay_out(manifest, blob_paths: dict[str, Path], root: Path) -> None:
    """Create each manifest entry under `root` from its cached blob (hard link, else a copy)."""
    for rel, digest in manifest:
        pure = PurePosixPath(rel)
        if pure.is_absolute() or ".." in pure.parts:
            raise ValueError(f"input path {rel!r} escapes the task folder")
        dest = root.joinpath(*pure.parts)
        dest.parent.mkdir(parents=True, exist_ok=True)
        src = blob_paths[digest]
        try:
            os.link(src, dest)
        except OSError:
            dest.write_bytes(src.read_bytes())
