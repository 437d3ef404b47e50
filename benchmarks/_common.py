"""Shared helpers of the benchmark scripts: machine description, timing, JSON-lines output."""

from __future__ import annotations

import json
import os
import platform
import time


def machine() -> str:
    """One line naming the CPU, core count and Python: benchmark figures are only comparable on
    the same machine."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def best_time(function, repeat: int = 5, min_time: float = 0.2) -> float:
    """Best wall time (s) of one call over ``repeat`` rounds, each long enough to time reliably.

    The machines are noisy: the best of several rounds is the figure least affected by other load.
    """
    function()  # warm-up: numba compilation, caches
    best = float("inf")
    for _ in range(repeat):
        calls, start = 0, time.perf_counter()
        while True:
            function()
            calls += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        best = min(best, elapsed / calls)
    return best


class Report:
    """Collects figures, prints a table as they come and the JSON lines at the end."""

    def __init__(self):
        self.machine = machine()
        self.rows = []
        print(f"machine: {self.machine}")

    def add(self, name: str, value: float, unit: str, threads: int):
        self.rows.append({"name": name, "value": value, "unit": unit, "threads": threads,
                          "machine": self.machine})
        print(f"{name:55s} {value:14.4g} {unit:12s} threads={threads}")

    def finish(self):
        for row in self.rows:
            print(json.dumps(row))
