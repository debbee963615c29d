"""Progress lines on stderr for long batch runs (issue 18: 200 surfaces in diagnose, the
teapot's render).

A Progress is made once the inputs are read and checked (every refusal comes before it: a
refused run prints its one line and nothing else) and is quiet for the first AFTER seconds, so
short runs print nothing. From then on each stage reports at most one line every EVERY seconds,
plus the stage's last step:

    offset_inspector: progress: diagnostics of the base surfaces 120/200 (60 %): p119, 41 s

Each stage is a callable (fraction, message) as core.offset's `progress` option takes. A
stderr that cannot be written is ignored (progress is no result). A command that fails after
progress lines were printed still ends with its one line "offset_inspector: <reason>" (the last
line on stderr).
"""
import math
import os
import sys
import time

PROG = "offset_inspector"
AFTER = 5.0   # seconds of work before the first progress line (short runs print none); the
# environment variable OFFSET_INSPECTOR_PROGRESS_AFTER overrides it (seconds, or "off")
EVERY = 2.0   # seconds at least between two lines of one stage (its last step excepted)


class Progress:
    """Progress of one command run; `stage(name, total)` gives the callable of one stage."""

    def __init__(self, after=None, every=None, stream=None):
        self.started = time.perf_counter()
        self.after = after_seconds() if after is None else after
        self.every = EVERY if every is None else every
        self.stream = stream
        self.last = -math.inf
        self.lines = 0

    def stage(self, name, total=None):
        """A callable(fraction, message): the stage's progress; with `total` (a count of
        surfaces, pictures) the line shows the step done as done/total."""
        def report(fraction, message=""):
            self.report(name, fraction, message, total)
        return report

    def report(self, stage, fraction, message="", total=None):
        now = time.perf_counter()
        fraction = min(max(float(fraction), 0.0), 1.0)
        if now - self.started < self.after:
            return
        if now - self.last < self.every and fraction < 1.0:
            return
        self.last = now
        count = f" {round(fraction * total)}/{total}" if total else ""
        what = f": {message}" if message else ""
        line = (f"{PROG}: progress: {stage}{count} ({100 * fraction:.0f} %){what}, "
                f"{now - self.started:.0f} s")
        try:
            print(line, file=self.stream or sys.stderr, flush=True)
            self.lines += 1
        except (OSError, ValueError):
            pass


def after_seconds():
    """AFTER, or OFFSET_INSPECTOR_PROGRESS_AFTER when set: a number of seconds, or off / never
    (no progress lines at all); a value that is neither is ignored."""
    value = os.environ.get("OFFSET_INSPECTOR_PROGRESS_AFTER", "").strip().lower()
    if value in ("off", "never"):
        return math.inf
    try:
        seconds = float(value)
    except ValueError:
        return AFTER
    return seconds if seconds >= 0 else AFTER
