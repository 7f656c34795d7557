"""Progress of a reproduction (`Progress`: a bar, a line per stage, or
nothing) and the time it will take (`estimate`, `record`).
"""

import json
import os
import sys
import time

__all__ = ["Progress", "MODES", "estimate", "record", "duration"]

MODES = ("bar", "lines", "off")

#: The timings' file in the disk cache (`flc_blocks.simulation.cache_dir`).
TIMINGS = "reproduce_timings.json"


def duration(seconds):
    """A time as ``"42 s"``, ``"3 min"`` or ``"2.5 h"``.

    Examples
    --------
    >>> duration(42.4), duration(180.0), duration(9000.0)
    ('42 s', '3 min', '2.5 h')
    """
    if seconds < 100:
        return f"{seconds:.0f} s"
    if seconds < 6000:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """Runs done and the current stage on ``stream`` (stderr): ``total``
    runs expected, ``mode`` "bar" (tqdm if installed), "lines" or "off"
    (default: a bar on a terminal), ``programs`` the runs use."""

    def __init__(self, total, mode=None, stream=None, programs=()):
        self.stream = sys.stderr if stream is None else stream
        if mode is None:
            tty = getattr(self.stream, "isatty", lambda: False)()
            mode = "bar" if tty else "lines"
        if mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
        self.mode, self.label, self.start = mode, "", time.time()
        self.total, self.done, self.skipped = int(total), 0, 0
        self.programs, self._used = set(programs), set()
        self._runs = [0.0, 0]           # seconds and runs of known programs
        self._first = [0.0, 0]          # seconds and count of first uses
        self._tqdm, self._width = None, 0
        if mode == "bar":
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self._tqdm = tqdm(total=self.total, file=self.stream,
                                  unit="run", dynamic_ncols=True, leave=True)

    def left(self):
        """Seconds left at the pace so far, with the programs' first uses."""
        if not self._runs[1]:
            return None
        first = self._first[0] / self._first[1] if self._first[1] else 0.0
        return self._runs[0] / self._runs[1] * max(
            0, self.total - self.done - self.skipped) + \
            first * len(self.programs - self._used)

    def timed(self, seconds, runs, program=None):
        """Count ``runs`` made in ``seconds``, a ``program``'s first use."""
        if program is None:
            self._runs[0] += seconds
            self._runs[1] += runs
            return
        pace = self._runs[0] / self._runs[1] if self._runs[1] else 0.0
        self._used.add(program)
        self._first[0] += max(0.0, seconds - pace * runs)
        self._first[1] += 1

    def _when(self):
        left, elapsed = self.left(), f"{time.time() - self.start:4.0f} s"
        return elapsed if left is None else \
            f"{elapsed}, ~{duration(left)} left"

    def stage(self, label):
        """Name what comes next, whole."""
        self.label = label
        if self.mode == "lines":
            self._line(f"[{self._when()}] {label}")
        elif self._tqdm is not None:
            self._tqdm.set_description_str(label)
        elif self.mode == "bar":
            self._moved(0)

    def note(self, text):
        """A line of its own (above the bar), e.g. a compile."""
        if self._tqdm is not None:
            self._tqdm.write(text, file=self.stream)
        elif self.mode == "bar":
            self.stream.write("\r" + " " * self._width + "\r" + text + "\n")
            self._moved(0)
        elif self.mode == "lines":
            self._line(f"[{self._when()}] {text}")

    def _line(self, text):
        self.stream.write(text + "\n")
        self.stream.flush()

    def advance(self, n=1):
        """Count ``n`` more runs done."""
        self.done += int(n)
        self._moved(n)

    def skip(self, n):
        """Count ``n`` runs that cannot be made: the bar still ends full."""
        self.skipped += int(n)
        self._moved(n)

    def _moved(self, n):
        if self._tqdm is not None:
            self._tqdm.update(int(n))
        elif self.mode == "bar":
            done = self.done + self.skipped
            k = min(30, int(30 * done / max(self.total, 1)))
            text = (f"\r[{'#' * k}{'.' * (30 - k)}] {done}/{self.total} "
                    f"runs, {self._when()}: {self.label}")
            self.stream.write(text.ljust(self._width))
            self._width = max(self._width, len(text))
            self.stream.flush()

    def close(self):
        """End the bar."""
        if self._tqdm is not None:
            self._tqdm.close()
        elif self.mode == "bar":
            self._line("")


def _key(study):
    return f"{study.realization()}, input hold {study.input_hold}"


def _timings():
    from ..simulation.cache import cache_dir
    path = cache_dir() / TIMINGS
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    return path, data if isinstance(data, dict) else {}


def estimate(study, runs):
    """Seconds ``runs`` runs of ``study`` take at the pace of the last
    reproduction timed here with its realization, or None."""
    rate = _timings()[1].get(_key(study))
    if not isinstance(rate, (int, float)) or isinstance(rate, bool):
        return None
    return rate * runs * study.t_end


def record(study, runs, seconds):
    """Keep a finished reproduction's seconds per simulated second."""
    path, data = _timings()
    data[_key(study)] = seconds / max(runs * study.t_end, 1e-9)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        part = path.with_name(f".{path.name}.{os.getpid()}")
        part.write_text(json.dumps(data, indent=1, sort_keys=True))
        os.replace(part, path)                  # whole or not at all
    except OSError:
        pass                            # no writable cache: no estimate
