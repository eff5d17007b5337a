"""How loaded the machine was during a benchmark (these machines are shared and noisy)."""
from __future__ import annotations

import os


def cpu_ticks():
    """(busy, total) jiffies of all cores from /proc/stat, or None where there is no /proc."""
    try:
        with open("/proc/stat") as fh:
            vals = [int(v) for v in fh.readline().split()[1:]]
    except OSError:
        return None
    idle = vals[3] + vals[4]
    return sum(vals) - idle, sum(vals)


def load_note(start) -> str:
    """A line saying how busy the cores were since ``start = cpu_ticks()``."""
    end = cpu_ticks()
    if start is None or end is None or end[1] == start[1]:
        return "machine load: unknown"
    busy = (end[0] - start[0]) / (end[1] - start[1])
    return (f"machine load during the run: {100 * busy:.0f}% of {os.cpu_count()} cores busy "
            "(this benchmark and anything else running)")
