"""Fixtures: the real glint, test scenes, Dask clusters and a single-node Slurm, all on 127.0.0.1.

Every process a fixture starts is stopped by its PID (SIGTERM, then SIGKILL after a grace period).
A test that needs something missing (glint, Slurm, munge) is skipped with the reason, unless
GLINT_FARM_REQUIRE=1 (CI sets it): then it fails, so a green CI means everything ran.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CORNELL = REPO / "examples" / "cornell.toml"
CUBE = REPO / "tests" / "data" / "meshes" / "cube.obj"


def need(condition: bool, why: str) -> None:
    """Skip (print why) when `condition` is false, or fail when CI requires everything."""
    if condition:
        return
    if os.environ.get("GLINT_FARM_REQUIRE") == "1":
        pytest.fail(f"required but missing: {why}")
    print(f"skipped: {why}", file=sys.stderr)
    pytest.skip(why)


@pytest.fixture(scope="session")
def glint_bin() -> str:
    """The real glint: $GLINT_BIN, else target/release/glint of this repository."""
    path = os.environ.get("GLINT_BIN") or str(REPO / "target" / "release" / "glint")
    need(os.access(path, os.X_OK), f"no glint binary at {path} (set GLINT_BIN)")
    probe = subprocess.run([path, "plan", "--help"], capture_output=True)
    need(probe.returncode == 0, f"{path} has no `plan` command (needs the farm commands)")
    os.environ["GLINT_BIN"] = path
    return path


def write_scene(folder: Path, *, width: int, height: int, spp: int, mesh: bool = False) -> Path:
    """A copy of examples/cornell.toml at another size and spp, in `folder/scenes/`.

    With `mesh`, a cube mesh read from `../meshes/cube.obj` (outside the scene's folder) is added,
    so the input layout on workers must keep relative paths.
    """
    text = CORNELL.read_text()
    text = re.sub(r"(?m)^width = \d+", f"width = {width}", text)
    text = re.sub(r"(?m)^height = \d+", f"height = {height}", text)
    text = re.sub(r"(?m)^spp = \d+", f"spp = {spp}", text)
    if mesh:
        (folder / "meshes").mkdir(parents=True, exist_ok=True)
        shutil.copy(CUBE, folder / "meshes" / "cube.obj")
        text += (
            '\n[[objects]]\ntype = "mesh"\nfile = "../meshes/cube.obj"\nmaterial = "white"\n'
            "transform = [ { scale = 0.25 }, { translate = [0.3, 1.3, 0.2] } ]\n"
        )
    (folder / "scenes").mkdir(parents=True, exist_ok=True)
    path = folder / "scenes" / "cornell.toml"
    path.write_text(text)
    return path


def reference(glint: str, scene: Path, out: Path, *extra: str) -> bytes:
    """A one-machine `glint render` of `scene`: the bytes a farm must reproduce."""
    subprocess.run(
        [glint, "render", str(scene), "-o", str(out), "--quiet", *extra],
        check=True,
        capture_output=True,
    )
    return out.read_bytes()


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(proc: subprocess.Popen, grace: float = 10.0) -> None:
    """Stop one process we started, by its PID: SIGTERM, then SIGKILL after `grace` seconds."""
    if proc.poll() is not None:
        return
    os.kill(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=grace)


def wait_until(condition, timeout: float, what: str, poll: float = 0.1):
    """Poll `condition` until it returns something truthy; fail naming `what` after `timeout`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class DaskProcesses:
    """A `dask scheduler` and `dask worker` processes started with subprocess on 127.0.0.1."""

    def __init__(self, root: Path, workers: int, nanny: bool = False):
        self.root = root
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.caches: list[Path] = []
        self.dask = str(Path(sys.executable).with_name("dask"))
        log = open(root / "scheduler.log", "wb")  # noqa: SIM115 (closed with the process)
        self.scheduler = subprocess.Popen(
            [self.dask, "scheduler", "--host", "127.0.0.1", "--port", str(self.port)]
            + ["--no-dashboard", "--no-show"],
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        self.procs.append(self.scheduler)
        self.nanny = nanny
        # every worker's Dask directory (and so its part folders) under root, not in /tmp
        self.scratch = root / "scratch"
        for _ in range(workers):
            self.start_worker()

    def start_worker(self) -> subprocess.Popen:
        """Start one more 1-thread worker (`w0`, `w1`, ...) with a glint cache of its own."""
        i = len(self.workers)
        cache = self.root / f"cache-{i}"
        self.caches.append(cache)
        env = dict(os.environ, GLINT_FARM_CACHE=str(cache))
        wlog = open(self.root / f"worker-{i}.log", "wb")  # noqa: SIM115
        proc = subprocess.Popen(
            [self.dask, "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1"]
            + ["--name", f"w{i}", "--no-dashboard", "--local-directory", str(self.scratch)]
            + ([] if self.nanny else ["--no-nanny"]),
            stdout=wlog,
            stderr=subprocess.STDOUT,
            env=env,
        )
        self.procs.append(proc)
        self.workers.append(proc)
        return proc

    def client(self):
        """A Client connected once all workers have joined."""
        from distributed import Client

        client = Client(self.address, timeout="30s")
        client.wait_for_workers(len(self.workers), timeout=60)
        return client

    def close(self) -> None:
        """Stop the workers, then the scheduler, each by its PID."""
        for proc in reversed(self.procs):
            stop(proc)


@pytest.fixture
def dask_processes(tmp_path, glint_bin):
    """Factory: `dask_processes(n)` starts a scheduler and n 1-thread workers (no nanny)."""
    started: list[DaskProcesses] = []

    def start(workers: int = 2, nanny: bool = False) -> DaskProcesses:
        folder = tmp_path / f"dask-{len(started)}"
        folder.mkdir()
        cluster = DaskProcesses(folder, workers, nanny)
        started.append(cluster)
        return cluster

    yield start
    for cluster in started:
        cluster.close()


@pytest.fixture(scope="module")
def local_client(glint_bin):
    """A LocalCluster of 2 worker processes (1 thread each) on 127.0.0.1, and its Client."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        env={"GLINT_BIN": glint_bin},
    )
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


# ---------------------------------------------------------------- single-node Slurm


class Slurm:
    """munged, slurmctld and slurmd on loopback with every file in one temporary folder."""

    def __init__(self, root: Path):
        self.root = root
        self.procs: list[subprocess.Popen] = []
        try:
            self._boot()
        except BaseException:
            self.close()
            raise

    def _boot(self) -> None:
        root = self.root
        root.chmod(0o755)
        key_dir, sock_dir = root / "munge", root / "munge-socket"
        key_dir.mkdir(mode=0o700)
        sock_dir.mkdir(mode=0o755)
        for sub in ("state", "spool", "log"):
            (root / sub).mkdir()
        key = key_dir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self.socket = sock_dir / "munge.socket"
        self._start(
            "munged",
            [
                "munged",
                "--foreground",
                f"--key-file={key}",
                f"--socket={self.socket}",
                f"--pid-file={key_dir / 'munged.pid'}",
                f"--log-file={key_dir / 'munged.log'}",
                f"--seed-file={key_dir / 'munged.seed'}",
            ],
        )
        wait_until(self.socket.exists, 10, "the munge socket")
        self.conf = root / "slurm.conf"
        self.conf.write_text(self._config())
        self.env = dict(os.environ, SLURM_CONF=str(self.conf))
        self._start("slurmctld", ["slurmctld", "-D", "-i"])
        self._start("slurmd", ["slurmd", "-D", "-N", "localhost"])
        wait_until(self._idle, 30, "the Slurm node to be idle (see log/)")

    def _config(self) -> str:
        probe = subprocess.run(["slurmd", "-C"], capture_output=True, text=True, check=True)
        node = probe.stdout.splitlines()[0].split()
        hardware = " ".join(f for f in node if f.split("=")[0] in HARDWARE)
        user = subprocess.run(["id", "-un"], capture_output=True, text=True).stdout.strip()
        r = self.root
        return SLURM_CONF.format(
            ctld_port=free_port(),
            d_port=free_port(),
            user=user,
            socket=self.socket,
            root=r,
            hardware=hardware,
        )

    def _start(self, name: str, argv: list[str]) -> None:
        log = open(self.root / "log" / f"{name}.out", "wb")  # noqa: SIM115
        env = getattr(self, "env", None)
        self.procs.append(subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env))

    def _idle(self) -> bool:
        for proc in self.procs:
            if proc.poll() is not None:
                log = (self.root / "log").glob("*")
                text = "\n".join(p.read_text(errors="replace")[-2000:] for p in log)
                raise AssertionError(f"{proc.args[0]} exited with {proc.returncode}:\n{text}")
        out = self.run(["sinfo", "-h", "-o", "%T"], check=False).stdout
        return out.strip() == "idle"

    def run(self, argv: list[str], check: bool = True) -> subprocess.CompletedProcess:
        """Run a Slurm client command against this cluster."""
        return subprocess.run(argv, env=self.env, capture_output=True, text=True, check=check)

    def close(self) -> None:
        """Cancel what is left, then stop slurmd, slurmctld and munged by their PIDs."""
        if hasattr(self, "env"):
            self.run(["scancel", "--full", "--user", str(os.getuid())], check=False)
        for proc in reversed(self.procs):
            stop(proc)


HARDWARE = {"CPUs", "Boards", "SocketsPerBoard", "CoresPerSocket", "ThreadsPerCore", "RealMemory"}

SLURM_CONF = """\
ClusterName=glintfarmtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser={user}
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={socket}
CredType=cred/munge
MailProg=/bin/true
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/log/slurmctld.log
SlurmdLogFile={root}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1,sched_min_interval=100000
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=localhost NodeAddr=127.0.0.1 {hardware} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""


@pytest.fixture(scope="session")
def slurm():
    """A single-node Slurm cluster on loopback; SLURM_CONF points at it while it runs."""
    missing = [p for p in ("munged", "slurmctld", "slurmd", "sbatch") if not shutil.which(p)]
    need(not missing, f"{', '.join(missing)} not installed (apt-get install slurm-wlm munge)")
    root = Path(tempfile.mkdtemp(prefix="glint-slurm-"))
    cluster = Slurm(root)
    old = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(cluster.conf)
    try:
        yield cluster
    finally:
        cluster.close()
        if old is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = old
        shutil.rmtree(root, ignore_errors=True)


def need_frames(glint: str) -> None:
    """Skip (saying why) when this glint cannot render one frame of an animation yet.

    `--frame` comes with glint's animation work; the farm side is ready for it.
    """
    text = subprocess.run([glint, "render", "--help"], capture_output=True, text=True).stdout
    if "--frame" not in text:
        why = "this glint has no `render --frame` yet (animation support)"
        print(f"skipped: {why}", file=sys.stderr)
        pytest.skip(why)
