"""What the commands show on the terminal: a progress bar (only on a terminal), logging set
up once, and third-party chatter kept in the log unless --verbose asks for it."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
import time

# Set by setup_logging so that worker processes (spawned, so they share no logging state)
# know whether the user asked for --verbose.
VERBOSE_ENV = "VOXMOCAP_VERBOSE"

log = logging.getLogger("voxmocap.terminal")


def setup_logging(verbose: bool = False) -> None:
    os.environ[VERBOSE_ENV] = "1" if verbose else "0"
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, format="%(name)s: %(message)s")


def verbose() -> bool:
    return os.environ.get(VERBOSE_ENV) == "1"


@contextlib.contextmanager
def library_output_to_log(what: str):
    """Runs the block with the process's stdout and stderr (file descriptors 1 and 2, so C
    libraries' prints too) sent to a temporary file, whose lines then go to the log at INFO:
    seen with --verbose, never between progress bars. With --verbose the output passes."""
    if verbose():
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved_fds = (os.dup(1), os.dup(2))
    saved_streams = (sys.stdout, sys.stderr)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        text = open(sink.fileno(), "w", encoding="utf-8", errors="replace", closefd=False, buffering=1)
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        sys.stdout = sys.stderr = text  # Python's prints, wherever sys.stdout pointed
        try:
            yield
        finally:
            text.flush()
            sys.stdout, sys.stderr = saved_streams
            os.dup2(saved_fds[0], 1)
            os.dup2(saved_fds[1], 2)
            os.close(saved_fds[0])
            os.close(saved_fds[1])
            text.close()
            sink.seek(0)
            for line in sink.read().decode("utf-8", "replace").splitlines():
                if line.strip():
                    log.info("%s: %s", what, line)


class Progress:
    """One line on stderr, redrawn at most five times a second; nothing at all when the
    stream is not a terminal (a log file would fill with carriage-return frames)."""

    def __init__(self, total: int, label: str, stream=None, enabled: bool = True):
        self.total = max(1, total)
        self.label = label
        self.stream = stream or sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = enabled and bool(isatty and isatty())
        self.done = 0
        self.start = time.perf_counter()
        self._last = 0.0
        self._draw(force=True)

    def update(self, n: int = 1, note: str = "") -> None:
        self.done += n
        self._draw(note=note, force=self.done >= self.total)

    def _draw(self, note: str = "", force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.2:
            return
        self._last = now
        frac = min(1.0, self.done / self.total)
        elapsed = now - self.start
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} "
                          f"{elapsed:5.0f}s elapsed, {eta:4.0f}s left {note}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
