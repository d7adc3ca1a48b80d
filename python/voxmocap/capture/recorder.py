"""Recording a device source into a recording folder (one .oni a sensor, rig.json,
recording.json) until a time is up, a stop is asked for (Ctrl-C, SIGTERM) or the devices
end; every file is closed and recording.json completed whichever comes first."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from voxmocap import _core

# How long one wait for a frame set lasts: a stop is noticed within this.
POLL_MS = 200


@dataclass
class RecordResult:
    folder: Path
    info: dict                     # what recording.json holds (CaptureRecording.stop())
    frame_sets: int = 0            # frame sets read while recording
    seconds: float = 0.0
    stopped_by: str = "end"        # "end" (the devices finished), "time" or "signal"
    counters: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)

    @property
    def frames(self) -> dict[str, int]:
        """Frames in each sensor's .oni file."""
        return {s["name"]: s["frames"] for s in self.info["sensors"]}


def record_source(source: _core.CaptureSource, folder: str | Path, *, seconds: float | None = None,
                  stop: threading.Event | None = None,
                  on_frame_set: Callable[[_core.FrameSet], None] | None = None) -> RecordResult:
    """Records `source` into `folder` while reading its frame sets (a source nobody reads
    drops them from its queues, but the files get every frame the devices send)."""
    stop = stop or threading.Event()
    recording = source.record(str(folder))
    start = time.monotonic()
    frame_sets, stopped_by = 0, "end"
    try:
        while True:
            if stop.is_set():
                stopped_by = "signal"
                break
            if seconds is not None and time.monotonic() - start >= seconds:
                stopped_by = "time"
                break
            frame_set = source.next(timeout_ms=POLL_MS)
            if frame_set is not None:
                frame_sets += 1
                if on_frame_set is not None:
                    on_frame_set(frame_set)
            elif source.finished:
                break
    finally:
        info = recording.stop()
    return RecordResult(Path(folder), info, frame_sets, time.monotonic() - start, stopped_by,
                        source.counters(), source.events())


@contextlib.contextmanager
def stop_on_signals(stop: threading.Event, signals=(signal.SIGINT, signal.SIGTERM)):
    """Within the block, the signals set `stop` instead of ending the process, so that a
    recording ends with its files closed. Outside the main thread nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in signals}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
