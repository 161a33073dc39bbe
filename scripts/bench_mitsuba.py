#!/usr/bin/env python3
"""Time glint against Mitsuba 3 on the same scene, interleaved in one run.

For each (resolution, spp) configuration and each repetition, in an order that rotates every
repetition, this runs:

  glint       `glint render SCENE -o OUT.exr --spp N --width W --height H --stats S.json --quiet`
              timed twice: the `wall_seconds` of its stats JSON and the wall time of the whole
              process (start-up, parsing, BVH build, render, EXR write); with `--integrator
              whitted` it adds `--fresnel choose` (`--glint-fresnel`), since Mitsuba's paths
              follow one branch at glass where glint's default traces both;
  scalar_rgb  Mitsuba's CPU scalar variant, the `mi.render` call only;
  llvm_ad_rgb Mitsuba's JIT-compiled vectorised CPU variant, the `mi.render` call only.

Each renderer first does one warm-up render that is reported separately as `first_seconds`
("cold"): for llvm_ad_rgb it includes compiling the kernel, since by default Dr.Jit's on-disk
kernel cache is pointed at an empty folder (`--jit-cache fresh`). The timed renders then reuse
the kernel, as a long Mitsuba session would. Scene loading (`mi.load_dict`, which builds the
BVH) is timed once per variant and reported as `load_seconds`.

Besides wall time each measurement records the CPU time it used (getrusage), and the summary
records the load average before and after: the machine is shared, and CPU time per wall second
shows when a renderer did not get all cores.

The JSON summary (stdout, and --json FILE) has, per configuration, the medians per renderer and
the ratios glint / Mitsuba (< 1: glint is faster). Images go to --out-dir as EXR (linear) and PNG.

  python3 scripts/bench_mitsuba.py examples/cornell.toml --spp 16 64 --repetitions 5 --build
  python3 scripts/bench_mitsuba.py examples/cornell.toml --spp 16 --skip-glint
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import mitsuba_scene  # beside this script, whose folder Python puts first on sys.path

SCRIPT_DIR = Path(__file__).resolve().parent

VARIANTS = ("scalar_rgb", "llvm_ad_rgb")
# glint's --fresnel as the bench passes it; "scene" passes nothing (the scene file's own mode)
FRESNEL_MODES = ("scene", "split", "choose")


def cpu_model() -> str:
    """The processor's model name, as lscpu prints it."""
    try:
        output = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in output.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    return platform.processor() or "unknown"


def default_glint_binary() -> str | None:
    """The release binary that `cargo build --release` makes, else `glint` on PATH."""
    repository = SCRIPT_DIR.parent
    target_dir = Path(os.environ.get("CARGO_TARGET_DIR", repository / "target"))
    candidate = target_dir / "release" / "glint"
    if candidate.exists():
        return str(candidate)
    return shutil.which("glint")


def cargo_build_release() -> str:
    """Build glint's release binary (the repository's Cargo project) and return its path."""
    repository = SCRIPT_DIR.parent
    print("cargo build --release --bin glint", file=sys.stderr)
    subprocess.run(["cargo", "build", "--release", "--bin", "glint"], cwd=repository, check=True)
    target_dir = Path(os.environ.get("CARGO_TARGET_DIR", repository / "target"))
    return str(target_dir / "release" / "glint")


def describe(values: list[float]) -> dict[str, Any]:
    """Median, min, max and every run of a list of timings."""
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "runs": values,
    }


def _cpu_seconds(who: int) -> float:
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


class GlintRunner:
    """Runs the glint binary with the CLI of issue 2 and reads its --stats JSON."""

    def __init__(
        self,
        binary: str,
        scene: Path,
        out_dir: Path,
        threads: int | None,
        env: dict,
        name: str = "glint",
        fresnel: str = "scene",
    ):
        self.name = name
        self.fresnel = fresnel
        self.binary = binary
        self.scene = scene
        self.out_dir = out_dir
        self.threads = threads
        self.env = env
        self.last_stats: dict[str, Any] | None = None
        self.last_image: Path | None = None

    def run(self, width: int, height: int, spp: int, seed: int) -> dict[str, float]:
        """One render; returns stats wall seconds, process seconds and CPU seconds."""
        image = self.out_dir / f"{self.scene.stem}-{self.name}-{width}x{height}-{spp}spp.exr"
        with tempfile.TemporaryDirectory(prefix="glint-stats-") as stats_dir:
            stats_path = Path(stats_dir) / "stats.json"
            command = [
                self.binary, "render", str(self.scene),
                "-o", str(image),
                "--spp", str(spp),
                "--width", str(width),
                "--height", str(height),
                "--seed", str(seed),
                "--stats", str(stats_path),
                "--quiet",
            ]  # fmt: skip
            if self.threads:
                command += ["--threads", str(self.threads)]
            if self.fresnel != "scene":
                command += ["--fresnel", self.fresnel]
            cpu_before = _cpu_seconds(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            completed = subprocess.run(
                command, check=False, capture_output=True, text=True, env=self.env
            )
            process_seconds = time.perf_counter() - start
            cpu_seconds = _cpu_seconds(resource.RUSAGE_CHILDREN) - cpu_before
            if completed.returncode != 0:
                raise RuntimeError(
                    f"glint exited with {completed.returncode}: {' '.join(command)}\n"
                    f"{completed.stderr.strip()}"
                )
            if not stats_path.exists():
                raise RuntimeError(f"glint wrote no stats file: {' '.join(command)}")
            with open(stats_path) as handle:
                stats = json.load(handle)
        if "wall_seconds" not in stats:
            raise RuntimeError(f"glint's stats JSON has no wall_seconds: {sorted(stats)}")
        self.last_stats = stats
        self.last_image = image
        result = {
            # the render alone, comparable with Mitsuba's render_seconds: glint's own wall_seconds
            # covers the whole run (parse, build, write) since it reports each part separately
            "wall_seconds": float(stats.get("render_seconds", stats["wall_seconds"])),
            "process_seconds": process_seconds,
            "cpu_seconds": cpu_seconds,
        }
        if "rays_per_second" in stats:
            result["rays_per_second"] = float(stats["rays_per_second"])
        return result


class MitsubaRunner:
    """One Mitsuba variant with the glint scene loaded; times `mi.render` only."""

    def __init__(self, variant: str, scene: Path, options: dict[str, Any]):
        import mitsuba as mi

        self.name = variant
        self.variant = variant
        self.scene_path = scene
        self.options = options
        self.scenes: dict[tuple[int, int, int], Any] = {}
        self.load_seconds: dict[tuple[int, int, int], float] = {}
        self.warnings: list[str] = []
        self.last_image = None
        mi.set_variant(variant)

    def _scene_for(self, width: int, height: int, spp: int):
        import mitsuba as mi

        key = (width, height, spp)
        if key not in self.scenes:
            conversion = mitsuba_scene.load_glint_scene(
                self.scene_path, width=width, height=height, spp=spp, **self.options
            )
            self.warnings = conversion.warnings
            self.emitter_samples = conversion.emitter_samples
            start = time.perf_counter()
            self.scenes[key] = mi.load_dict(conversion.scene_dict)
            self.load_seconds[key] = time.perf_counter() - start
            conversion.temp_dir.cleanup()
        return self.scenes[key]

    def run(self, width: int, height: int, spp: int, seed: int) -> dict[str, float]:
        """One render (after loading the scene if needed); wall and CPU seconds."""
        import drjit as dr
        import mitsuba as mi

        mi.set_variant(self.variant)
        scene = self._scene_for(width, height, spp)
        dr.sync_thread()
        cpu_before = _cpu_seconds(resource.RUSAGE_SELF)
        start = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=seed)
        dr.eval(image)
        dr.sync_thread()  # the LLVM backend launches kernels asynchronously
        seconds = time.perf_counter() - start
        cpu_seconds = _cpu_seconds(resource.RUSAGE_SELF) - cpu_before
        self.last_image = image
        return {"render_seconds": seconds, "cpu_seconds": cpu_seconds}

    def save_image(self, out_dir: Path, width: int, height: int, spp: int, integrator: str) -> Path:
        """Write the last render as linear EXR and sRGB PNG; returns the EXR path."""
        import mitsuba as mi

        mi.set_variant(self.variant)
        stem = (
            f"{self.scene_path.stem}-mitsuba-{self.variant}-{integrator}-{width}x{height}-{spp}spp"
        )
        exr = out_dir / f"{stem}.exr"
        mi.util.write_bitmap(str(exr), self.last_image, write_async=False)
        mi.util.write_bitmap(str(out_dir / f"{stem}.png"), self.last_image, write_async=False)
        return exr


def image_mean_rgb(path: Path) -> list[float] | None:
    """Mean linear RGB of an EXR clipped to [0, 1], for a brightness sanity check.

    Clipping keeps the directly visible light (whose radiance the emitter scale makes differ
    between the renderers) from dominating the mean: this is the brightness a PNG shows.
    """
    import mitsuba as mi
    import numpy as np

    try:
        pixels = np.array(mi.Bitmap(str(path)), dtype=np.float64)
    except Exception:  # noqa: BLE001  (any unreadable file just gives no number)
        return None
    clipped = np.clip(pixels.reshape(-1, pixels.shape[-1])[:, :3], 0.0, 1.0)
    return [float(v) for v in clipped.mean(axis=0)]


def png_from_exr(exr: Path) -> Path:
    """An sRGB PNG next to an EXR (for glint's output, which the timed runs write as EXR)."""
    import mitsuba as mi

    png = exr.with_suffix(".png")
    bitmap = mi.Bitmap(str(exr)).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True
    )
    bitmap.write(str(png))
    return png


def summarize(measurements: list[dict[str, float]]) -> dict[str, Any]:
    """Per-key statistics over a list of measurement dicts."""
    return {key: describe([m[key] for m in measurements]) for key in measurements[0]}


def run_configuration(
    runners: list[Any], width: int, height: int, spp: int, repetitions: int, seed: int
) -> dict[str, Any]:
    """Warm-up once per renderer, then `repetitions` rounds in rotating order."""
    first: dict[str, dict[str, float]] = {}
    for runner in runners:
        print(f"[{width}x{height} {spp} spp] warm-up {runner.name}", file=sys.stderr)
        first[runner.name] = runner.run(width, height, spp, seed)
    timed: dict[str, list[dict[str, float]]] = {runner.name: [] for runner in runners}
    for repetition in range(repetitions):
        shift = repetition % len(runners)
        order = runners[shift:] + runners[:shift]
        for runner in order:
            measurement = runner.run(width, height, spp, seed + 1 + repetition)
            timed[runner.name].append(measurement)
            main_key = "wall_seconds" if isinstance(runner, GlintRunner) else "render_seconds"
            print(
                f"[{width}x{height} {spp} spp] rep {repetition + 1}/{repetitions} "
                f"{runner.name}: {measurement[main_key]:.3f} s",
                file=sys.stderr,
            )
    result: dict[str, Any] = {}
    for runner in runners:
        entry: dict[str, Any] = {
            "first": first[runner.name],
            **summarize(timed[runner.name]),
        }
        if isinstance(runner, MitsubaRunner):
            entry["load_seconds"] = runner.load_seconds[(width, height, spp)]
        result[runner.name] = entry
    return result


def ratios(result: dict[str, Any]) -> dict[str, float]:
    """glint / Mitsuba time ratios from one configuration's medians (< 1: glint faster).

    With a baseline glint (`--glint-baseline`) the same ratios are given for it under the prefix
    `glint_baseline_`, and `glint_over_glint_baseline_{wall,cpu}` compare the two glints.
    """
    out: dict[str, float] = {}
    for name in ("glint", "glint_baseline"):
        if name not in result:
            continue
        glint = result[name]
        for variant in VARIANTS:
            if variant not in result:
                continue
            mitsuba = result[variant]
            render = mitsuba["render_seconds"]["median"]
            out[f"{name}_wall_over_{variant}_render"] = glint["wall_seconds"]["median"] / render
            out[f"{name}_process_over_{variant}_load_plus_render"] = glint["process_seconds"][
                "median"
            ] / (mitsuba["load_seconds"] + render)
            # CPU time is less disturbed by other processes on a shared machine than wall time
            # (glint's includes its whole process: start-up, parsing, BVH build, image writing).
            out[f"{name}_cpu_over_{variant}_render_cpu"] = (
                glint["cpu_seconds"]["median"] / mitsuba["cpu_seconds"]["median"]
            )
    if "glint" in result and "glint_baseline" in result:
        for key, short in (("wall_seconds", "wall"), ("cpu_seconds", "cpu")):
            out[f"glint_over_glint_baseline_{short}"] = (
                result["glint"][key]["median"] / result["glint_baseline"][key]["median"]
            )
    return out


def main(argv: list[str] | None = None) -> int:
    """Parse the command line, run every configuration, print the JSON summary."""
    parser = argparse.ArgumentParser(
        description="Time glint against Mitsuba 3 (scalar_rgb, llvm_ad_rgb) on one scene.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("scene", type=Path, help="glint scene (.toml)")
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--height", type=int, default=512)
    parser.add_argument("--spp", type=int, nargs="+", default=[16], help="one or more spp values")
    parser.add_argument("--repetitions", "-n", type=int, default=5, help="timed runs per renderer")
    parser.add_argument(
        "--glint", default=None,
        help="glint binary (default: $CARGO_TARGET_DIR or target/ release/glint, else PATH)",
    )  # fmt: skip
    parser.add_argument(
        "--glint-baseline", default=None, metavar="PATH",
        help="a second glint binary (say, an older build) timed in the same rotation",
    )  # fmt: skip
    parser.add_argument(
        "--build",
        action="store_true",
        help="run `cargo build --release` first and use that",
    )
    parser.add_argument("--skip-glint", action="store_true", help="time Mitsuba only")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    parser.add_argument(
        "--integrator", choices=mitsuba_scene.INTEGRATORS, default="direct",
        help="Mitsuba integrator: direct (one bounce) or path (max_depth = glint's + 2)",
    )  # fmt: skip
    parser.add_argument(
        "--glint-fresnel", choices=FRESNEL_MODES, default=None,
        help="glint's --fresnel: scene (the scene file's), split or choose (default: choose with"
        " --integrator whitted, whose Mitsuba paths follow one branch at glass, else scene)",
    )  # fmt: skip
    parser.add_argument(
        "--glint-baseline-fresnel", choices=FRESNEL_MODES, default=None,
        help="the same for --glint-baseline (default: as --glint-fresnel); with the same binary"
        " for both, times split against choose in one rotation",
    )  # fmt: skip
    parser.add_argument(
        "--deeper-emitter-samples", type=int, default=None,
        help="whitted: Mitsuba light samples at the end of a mirror or glass chain (default:"
        " one per light, as glint takes)",
    )  # fmt: skip
    parser.add_argument("--sampler", default="independent", help="Mitsuba sampler plugin")
    parser.add_argument(
        "--emitter-samples", type=int, default=None,
        help="Mitsuba light samples per shading point (default: the scene's, as glint)",
    )  # fmt: skip
    parser.add_argument("--threads", type=int, default=None, help="threads for every renderer")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out-dir", type=Path, default=Path("bench-out/mitsuba"))
    parser.add_argument("--json", type=Path, default=None, help="also write the summary here")
    parser.add_argument(
        "--jit-cache", choices=("fresh", "keep"), default="fresh",
        help="fresh: empty Dr.Jit kernel cache, so `first` includes kernel compilation",
    )  # fmt: skip
    args = parser.parse_args(argv)

    if not args.scene.exists():
        parser.error(f"{args.scene}: no such file")
    args.out_dir.mkdir(parents=True, exist_ok=True)
    child_env = dict(os.environ)

    glint_binary = None
    if not args.skip_glint:
        glint_binary = cargo_build_release() if args.build else args.glint or default_glint_binary()
        if not glint_binary or not (os.path.exists(glint_binary) or shutil.which(glint_binary)):
            parser.error("glint binary not found: pass --glint PATH or --skip-glint")

    # Dr.Jit keeps compiled kernels in $HOME/.drjit; an empty HOME makes the first render cold.
    jit_home = None
    if "llvm_ad_rgb" in args.variants:
        mitsuba_scene.setup_llvm_library()
        if args.jit_cache == "fresh":
            jit_home = tempfile.TemporaryDirectory(prefix="drjit-home-")
            os.environ["HOME"] = jit_home.name

    import drjit as dr
    import mitsuba as mi

    if args.threads:
        dr.set_thread_count(args.threads)

    options = {
        "integrator": args.integrator,
        "sampler": args.sampler,
        "emitter_samples": args.emitter_samples,
        "deeper_emitter_samples": args.deeper_emitter_samples,
    }
    # equal work: Mitsuba's whitted paths take one branch at a dielectric, as glint's "choose"
    if args.glint_fresnel is None:
        args.glint_fresnel = "choose" if args.integrator == "whitted" else "scene"
    if args.glint_baseline_fresnel is None:
        args.glint_baseline_fresnel = args.glint_fresnel
    runners: list[Any] = []
    if glint_binary:
        runners.append(
            GlintRunner(
                glint_binary,
                args.scene.resolve(),
                args.out_dir,
                args.threads,
                child_env,
                fresnel=args.glint_fresnel,
            )
        )
        if args.glint_baseline:
            runners.append(
                GlintRunner(
                    args.glint_baseline,
                    args.scene.resolve(),
                    args.out_dir,
                    args.threads,
                    child_env,
                    name="glint_baseline",
                    fresnel=args.glint_baseline_fresnel,
                )
            )
    for variant in args.variants:
        runners.append(MitsubaRunner(variant, args.scene, options))

    summary: dict[str, Any] = {
        "scene": str(args.scene),
        "machine": {
            "cpu": cpu_model(),
            "logical_cpus": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "mitsuba": mi.__version__,
            "drjit": dr.__version__,
            "drjit_libllvm_path": os.environ.get("DRJIT_LIBLLVM_PATH"),
            "threads": args.threads or os.cpu_count(),
        },
        "settings": {
            "width": args.width,
            "height": args.height,
            "repetitions": args.repetitions,
            "integrator": args.integrator,
            "sampler": args.sampler,
            "emitter_samples_override": args.emitter_samples,
            "deeper_emitter_samples_override": args.deeper_emitter_samples,
            "glint_fresnel": args.glint_fresnel,
            "glint_baseline_fresnel": args.glint_baseline_fresnel,
            "seed": args.seed,
            "jit_cache": args.jit_cache,
            "glint": glint_binary,
            "glint_baseline": args.glint_baseline,
        },
        "configurations": [],
    }

    for spp in args.spp:
        load_before = os.getloadavg()
        started = time.time()
        try:
            result = run_configuration(
                runners, args.width, args.height, spp, args.repetitions, args.seed
            )
        except (RuntimeError, json.JSONDecodeError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 1
        configuration: dict[str, Any] = {
            "width": args.width,
            "height": args.height,
            "spp": spp,
            "loadavg_before": list(load_before),
            "loadavg_after": list(os.getloadavg()),
            "elapsed_seconds": time.time() - started,
            "results": result,
            "ratios": ratios(result),
            "images": {},
            "mean_rgb_clipped": {},
        }
        for runner in runners:
            if isinstance(runner, MitsubaRunner):
                exr = runner.save_image(args.out_dir, args.width, args.height, spp, args.integrator)
                configuration["emitter_samples"] = runner.emitter_samples
                configuration["mitsuba_warnings"] = runner.warnings
            else:
                exr = runner.last_image
                configuration[f"{runner.name}_stats"] = runner.last_stats
                try:
                    png_from_exr(exr)
                except Exception as error:  # noqa: BLE001  (a PNG is a convenience only)
                    print(f"warning: no PNG for {exr}: {error}", file=sys.stderr)
            configuration["images"][runner.name] = str(exr)
            configuration["mean_rgb_clipped"][runner.name] = image_mean_rgb(exr)
        summary["configurations"].append(configuration)
        if args.json:  # after every configuration, so an interrupted run keeps what it has
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(summary, indent=2) + "\n")

    print(json.dumps(summary, indent=2))
    if jit_home is not None:
        jit_home.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
