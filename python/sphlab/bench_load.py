"""Other load on the host for the benchmarks: a process that burns a core, all the time or in
bursts (``--intermittent-load BURN_MS,SLEEP_MS``), as another job on a shared machine does.
Importing this module loads no engine (the levers' workers import the modules that use it before
they load their own build)."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from contextlib import contextmanager
from typing import Iterator

BURN = "while True: pass"
# burn for b seconds, sleep for s, again and again: a process that takes a core now and then
DUTY_BURN = ("import time\nb, s = {burn!r}, {sleep!r}\nwhile True:\n    t = time.perf_counter()\n"
             "    while time.perf_counter() - t < b: pass\n    time.sleep(s)\n")


def parse_duty(text: str | None) -> tuple[float, float] | None:
    """``--intermittent-load BURN_MS,SLEEP_MS`` as (burn_ms, sleep_ms); None for None."""
    if text is None:
        return None
    try:
        burn, sleep = (float(x) for x in text.split(","))
    except ValueError:
        raise ValueError(f"--intermittent-load {text!r}: expected BURN_MS,SLEEP_MS, e.g. 5,5") from None
    if not (math.isfinite(burn) and math.isfinite(sleep) and burn > 0 and sleep >= 0):
        raise ValueError(f"--intermittent-load {text!r}: BURN_MS must be finite and > 0, SLEEP_MS finite and >= 0")
    return burn, sleep


@contextmanager
def busy_core(duty: tuple[float, float] | None = None) -> Iterator[subprocess.Popen]:
    """A CPU-burning Python subprocess for the duration of the block: all the time, or with
    ``duty = (burn_ms, sleep_ms)`` in bursts of burn_ms every burn_ms + sleep_ms, as another
    process on a shared host does: each burst puts one of a 2-thread run's threads aside for a
    while, and the other waits for it at the next barrier. Raises RuntimeError if the burner
    does not start (a run labelled as loaded must be)."""
    code = BURN if duty is None else DUTY_BURN.format(burn=duty[0] / 1e3, sleep=duty[1] / 1e3)
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE)
    try:
        time.sleep(0.2)  # let it get scheduled
        if proc.poll() is not None:
            raise RuntimeError(f"the burner exited at once (status {proc.returncode}): "
                               f"{proc.stderr.read().decode(errors='replace')[-500:]}")  # type: ignore[union-attr]
        yield proc
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()  # type: ignore[union-attr]
