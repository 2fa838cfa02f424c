"""A throwaway single-node SLURM cluster on this machine, from the distribution's packages.

``LocalSlurm`` installs ``slurmctld``, ``slurmd``, ``slurm-client`` and ``munge`` with apt where they are
missing (root only), writes ``slurm.conf`` at SLURM's compiled-in default path, starts ``munged``,
``slurmctld`` and ``slurmd`` in the foreground as its own children, waits (bounded) for the node to be idle,
and on exit cancels what is left, stops the daemons by PID and removes the configuration.  What it can not do
(not root, no apt, no network, a SLURM configuration that it did not write) raises :class:`SlurmUnavailable`
with the reason; a cluster that does not come up raises :class:`SlurmFailed` with the daemons' log tails.
Its choices, and why, are in ``docs/slurm.md``.

    python -m mrcascade.slurm_local -- COMMAND...   # run COMMAND with the cluster up, then shut it down
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONF = Path("/etc/slurm/slurm.conf")  # compiled-in default: the plugin's job step clears SLURM_CONF
MARKER = "# throwaway single-node cluster of mrcascade.slurm_local"
PACKAGES = ("slurmctld", "slurmd", "slurm-client", "munge")
COMMANDS = ("slurmctld", "slurmd", "munged", "sbatch", "squeue", "sinfo", "scontrol", "scancel")
SBIN = ("/usr/sbin", "/usr/bin", "/sbin", "/bin")
MIN_JOB_AGE_S = 300  # squeue shows a finished job this long; the status check needs >= 3x its first delay


class SlurmUnavailable(RuntimeError):
    """SLURM cannot be set up on this machine (the reason says why): a test skips on it."""


class SlurmFailed(RuntimeError):
    """SLURM was set up but did not come up or stop as it should (the message holds the daemons' logs)."""


def which(name: str) -> str | None:
    return shutil.which(name) or shutil.which(name, path=os.pathsep.join(SBIN))


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False,
                          env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})  # fmt: skip


def install_packages(timeout: float = 600.0) -> float:
    """Install the packages where a command is missing; the seconds it took (0 when nothing was missing)."""
    if all(which(c) for c in COMMANDS):
        return 0.0
    if os.name != "posix" or os.geteuid() != 0:
        raise SlurmUnavailable("SLURM is not installed and installing it needs root")
    if which("apt-get") is None:
        raise SlurmUnavailable("SLURM is not installed and there is no apt-get to install it")
    start = time.monotonic()
    install = ["apt-get", "install", "-y", "--no-install-recommends", *PACKAGES]
    try:
        proc = _run(install, timeout)
        if proc.returncode != 0:  # a stale or missing package list: update once, then try again
            _run(["apt-get", "update"], timeout)
            proc = _run(install, timeout)
    except subprocess.TimeoutExpired as e:
        raise SlurmUnavailable(f"installing {' '.join(PACKAGES)} took over {timeout:.0f} s (no network?)") from e
    if proc.returncode != 0 or not all(which(c) for c in COMMANDS):
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-8:])
        raise SlurmUnavailable(f"apt-get could not install {' '.join(PACKAGES)} (no network?):\n{tail}")
    return time.monotonic() - start


def slurm_conf(state: Path, node: str, cpus: int, memory_mb: int, port: int) -> str:
    """The configuration: one node, one partition, no accounting database, no cgroups, no systemd."""
    lines = [
        MARKER,
        f"# state, logs and spool under {state}; removed again when the cluster stops",
        "ClusterName=mrcascade-local",
        f"SlurmctldHost={node}(127.0.0.1)",
        f"SlurmctldPort={port}",
        f"SlurmdPort={port + 1}",
        "SlurmUser=root",
        "AuthType=auth/munge",
        f"AuthInfo=socket={state / 'munge.socket'}",
        f"StateSaveLocation={state / 'ctld'}",
        f"SlurmdSpoolDir={state / 'd'}",
        f"SlurmctldPidFile={state / 'slurmctld.pid'}",
        f"SlurmdPidFile={state / 'slurmd.pid'}",
        f"SlurmctldLogFile={state / 'slurmctld.log'}",
        f"SlurmdLogFile={state / 'slurmd.log'}",
        "ProctrackType=proctrack/linuxproc",  # no cgroups
        "TaskPlugin=task/none",
        "JobAcctGatherType=jobacct_gather/none",
        "AccountingStorageType=accounting_storage/none",  # no slurmdbd: sacct cannot answer, squeue can
        "JobCompType=jobcomp/filetxt",  # finished jobs are still readable with sacct -c
        f"JobCompLoc={state / 'jobcomp.log'}",
        f"MinJobAge={MIN_JOB_AGE_S}",
        "SchedulerType=sched/backfill",
        "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_Core_Memory",  # memory is a consumable: a job asking for too much is refused
        "MpiDefault=none",
        "ReturnToService=2",
        "KillWait=5",
        "InactiveLimit=0",
        "SlurmdTimeout=60",
        f"NodeName={node} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN",
        f"PartitionName=local Nodes={node} Default=YES MaxTime=INFINITE State=UP",
    ]
    return "\n".join(lines) + "\n"


def _memory_mb() -> int:
    with open("/proc/meminfo") as f:
        total_kb = next(int(line.split()[1]) for line in f if line.startswith("MemTotal:"))
    return int(total_kb / 1024 * 0.9)  # leave the operating system a tenth


def _tail(path: Path, lines: int = 25) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except OSError:
        return f"({path} not written)"
    return "\n".join(text[-lines:]) or f"({path} is empty)"


def _port_free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


class LocalSlurm:
    """``with LocalSlurm() as cluster:`` a single-node SLURM cluster for the duration of the block."""

    def __init__(self, port: int = 16817, start_timeout: float = 60.0, install_timeout: float = 600.0):
        self.port = port
        self.start_timeout = start_timeout
        self.install_timeout = install_timeout
        self.node = socket.gethostname().split(".")[0]
        self.cpus = os.cpu_count() or 1
        self.state: Path | None = None
        self.daemons: dict[str, subprocess.Popen] = {}
        self.install_s = 0.0
        self.start_s = 0.0

    def __enter__(self) -> LocalSlurm:
        self.install_s = install_packages(self.install_timeout)
        if CONF.exists() and MARKER not in CONF.read_text(errors="replace"):
            raise SlurmUnavailable(f"{CONF} exists and was not written here (a real cluster?): left alone")
        for port in (self.port, self.port + 1):
            if not _port_free(port):
                raise SlurmUnavailable(f"port {port} is in use (another SLURM running?)")
        start = time.monotonic()
        self.state = Path(tempfile.mkdtemp(prefix="mrcascade-slurm-"))
        try:
            self._start()
        except BaseException:
            self.stop()
            raise
        self.start_s = time.monotonic() - start
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def _spawn(self, name: str, cmd: list[str]) -> None:
        assert self.state is not None
        out = open(self.state / f"{name}.out", "w")
        self.daemons[name] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                              start_new_session=True)  # fmt: skip
        out.close()

    def _start(self) -> None:
        state = self.state
        assert state is not None
        for sub in ("ctld", "d"):
            (state / sub).mkdir()
        CONF.parent.mkdir(parents=True, exist_ok=True)
        CONF.write_text(slurm_conf(state, self.node, self.cpus, _memory_mb(), self.port))
        key = Path("/etc/munge/munge.key")
        if not key.exists():
            subprocess.run([which("mungekey") or "mungekey", "--create", f"--keyfile={key}"], check=True, timeout=30)
        munged = [which("munged"), "--foreground", "--force", f"--socket={state / 'munge.socket'}",
                  f"--pid-file={state / 'munged.pid'}", f"--log-file={state / 'munged.log'}",
                  f"--seed-file={state / 'munged.seed'}", f"--key-file={key}"]  # fmt: skip
        self._spawn("munged", munged)
        self._wait(lambda: (state / "munge.socket").exists(), "munged to open its socket")
        self._spawn("slurmctld", [which("slurmctld"), "-D", "-i"])
        self._wait(lambda: _run(["sinfo", "-h"], 10).returncode == 0, "slurmctld to answer")
        self._spawn("slurmd", [which("slurmd"), "-D", "-N", self.node])
        self._wait(self._node_idle, f"node {self.node} to be idle")

    def _node_idle(self) -> bool:
        proc = _run(["sinfo", "-h", "-N", "-o", "%T"], 10)
        return proc.returncode == 0 and proc.stdout.strip().rstrip("*") == "idle"

    def _wait(self, ready, what: str) -> None:
        deadline = time.monotonic() + self.start_timeout
        while time.monotonic() < deadline:
            dead = [n for n, p in self.daemons.items() if p.poll() is not None]
            if dead:
                raise SlurmFailed(f"{', '.join(dead)} exited while waiting for {what}\n{self.logs()}")
            if ready():
                return
            time.sleep(0.2)
        raise SlurmFailed(f"timed out after {self.start_timeout:.0f} s waiting for {what}\n{self.logs()}")

    def logs(self) -> str:
        """The tails of every daemon's log and console output."""
        if self.state is None:
            return ""
        parts = []
        for name in ("munged", "slurmctld", "slurmd"):
            for path in (self.state / f"{name}.log", self.state / f"{name}.out"):
                if path.exists():
                    parts.append(f"--- {path.name} ---\n{_tail(path)}")
        return "\n".join(parts)

    def stepd_pids(self) -> list[int]:
        """PIDs of the job step daemons that slurmd started (they outlive a killed slurmd)."""
        pids = []
        for proc in Path("/proc").iterdir():
            if proc.name.isdigit():
                try:
                    if Path(os.readlink(proc / "exe")).name.startswith("slurmstepd"):
                        pids.append(int(proc.name))
                except OSError:
                    continue
        return pids

    def stop(self, timeout: float = 20.0) -> None:
        """Cancel every job, stop the daemons by PID (SIGTERM, then SIGKILL), remove the configuration."""
        if "slurmctld" in self.daemons and self.daemons["slurmctld"].poll() is None:
            _run(["scancel", "--full", "--quiet", "--user", str(os.getuid())], 10)
            deadline = time.monotonic() + timeout / 2
            while time.monotonic() < deadline and _run(["squeue", "-h", "-t", "R,CG,PD"], 10).stdout.strip():
                time.sleep(0.5)
        for name in ("slurmd", "slurmctld", "munged"):
            proc = self.daemons.get(name)
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout / 2)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(5)
        for pid in self.stepd_pids():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if CONF.exists() and MARKER in CONF.read_text(errors="replace"):
            CONF.unlink()
        if self.state is not None:
            shutil.rmtree(self.state, ignore_errors=True)
            self.state = None

    def running(self) -> list[str]:
        """The daemons still running (empty after ``stop``)."""
        return [name for name, proc in self.daemons.items() if proc.poll() is None]


def main(argv: list[str]) -> int:
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    if not argv:
        print(__doc__)
        return 2
    try:
        with LocalSlurm() as cluster:
            print(f"[slurm_local] up in {cluster.start_s:.1f} s (install {cluster.install_s:.1f} s)", flush=True)
            return subprocess.run(argv).returncode
    except SlurmUnavailable as e:
        print(f"[slurm_local] not available: {e}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
