"""Benchmark of a sweep: 4 campaigns of 3 objects on 1 worker, then 2 workers, then on Ray, in one run.

Prints the wall time of each and the workers' CPU seconds per campaign, the throughput
ratio (1 worker's wall / 2 workers'; target >= 1.7x on a 2-core machine), the peak memory
of a worker (resident memory of a pool worker and its own children, the head camera's
render server, sampled every 0.2 s; target <= 1 GiB), and
the Ray engine's overhead against the local pool for the same sweep: ``ray.init`` on
this machine, the sweep itself and ``ray.shutdown``.  The load average before and after
is printed too: the machine may be shared, and a loaded machine depresses the ratio.
Each sweep runs in a fresh temporary folder; the campaigns use the default cycle and
the grasp-pose model, the camera sensor, on wood.

    python bench/sweep.py [--objects sponge_s,metal_can,foam] [--no-ray]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import threading
import time
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bootstrap.api import run_sweep  # noqa: E402
from bootstrap.sweep.spec import parse_spec  # noqa: E402


def spec_text(objects: list[str]) -> str:
    listed = ", ".join(f'"{o}"' for o in objects)
    return f'[grid]\nseed = "0..3"\n[fixed]\nobjects = "bench"\n[lists]\nbench = [{listed}]\n'


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _rss_mib(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


class TreeMemory:
    """Samples, every 0.2 s, the resident memory of each child process of this one with its own children
    (a pool worker with its render server); ``peak_mib`` is the largest such sum seen."""

    def __init__(self) -> None:
        self.peak_mib = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        while not self._stop.wait(0.2):
            for worker in _children(os.getpid()):
                tree = [worker, *_children(worker)]
                self.peak_mib = max(self.peak_mib, sum(_rss_mib(pid) for pid in tree))

    def __enter__(self) -> "TreeMemory":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def children_cpu_s() -> float:
    """User + system CPU seconds of every finished child process so far (the local pool's workers)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_sweep(spec, engine: str, workers: int | None) -> float:
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as folder:
        started = time.perf_counter()
        status = run_sweep(spec, Path(folder) / "out", engine=engine, workers=workers)
        wall = time.perf_counter() - started
    if status.counts["done"] != len(status.points):
        raise SystemExit(f"bench: the sweep did not finish: {status.counts}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="sponge_s,metal_can,foam")
    parser.add_argument("--no-ray", action="store_true", help="Skip the Ray engine.")
    args = parser.parse_args()
    spec = parse_spec(tomllib.loads(spec_text(args.objects.split(","))), "bench", Path.cwd())
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    cpu0 = children_cpu_s()
    with TreeMemory() as memory:
        one = timed_sweep(spec, "local", 1)
        cpu1 = children_cpu_s()
        two = timed_sweep(spec, "local", 2)
        cpu2 = children_cpu_s()
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"4 campaigns x 3 objects ({args.objects})")
    print(f"local, 1 worker    {one:7.1f} s  ({4 / one * 3600:.0f} campaigns/h; workers' CPU {(cpu1 - cpu0) / 4:.1f} s a campaign)")
    print(f"local, 2 workers   {two:7.1f} s  ({4 / two * 3600:.0f} campaigns/h; workers' CPU {(cpu2 - cpu1) / 4:.1f} s a campaign)")
    print(f"throughput ratio   {one / two:7.2f}x  (target >= 1.7; on an idle machine it is at most the CPU ratio "
          f"{2 * (cpu1 - cpu0) / (cpu2 - cpu1):.2f}x)")
    print(f"peak memory of a worker {memory.peak_mib:.0f} MiB with its render server "
          f"(largest single process {peak_mib:.0f} MiB; target <= 1024)")
    if not args.no_ray:
        import ray

        started = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, object_store_memory=100 * 1024 * 1024, log_to_driver=False)
        init = time.perf_counter() - started
        try:
            on_ray = timed_sweep(spec, "ray", None)
        finally:
            started = time.perf_counter()
            ray.shutdown()
            down = time.perf_counter() - started
        print(f"ray, 2 CPUs        {on_ray:7.1f} s  (+ ray.init {init:.1f} s, ray.shutdown {down:.1f} s)")
        print(f"ray overhead       {on_ray - two:+7.1f} s on the sweep ({on_ray / two:.2f}x the local pool), "
              f"{on_ray + init + down - two:+.1f} s with init and shutdown")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
