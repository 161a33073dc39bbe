"""glint-farm: render glint scenes on many machines and merge the parts to the exact bytes.

Two engines share one splitting logic, `glint plan`:

- Dask (`render`): no shared file system; inputs travel as content-addressed bytes, parts come
  back as bytes and the client merges them.
- Slurm (`slurm.submit`): shared file system; an array job renders the parts and a dependent job
  merges them.

Example::

    from distributed import Client
    import glint_farm

    with Client("tcp://10.0.0.1:8786") as client:
        report = glint_farm.render("examples/cornell.toml", "cornell.png", client=client, parts=16)
    print(report.outputs, report.workers)
"""

from .dask_farm import RenderReport, check_workers, render
from .glint import FarmError, GlintFailed, PartTimeout, SceneError, VersionMismatch

__all__ = [
    "FarmError",
    "GlintFailed",
    "PartTimeout",
    "RenderReport",
    "SceneError",
    "VersionMismatch",
    "check_workers",
    "render",
]
__version__ = "0.1.0"
