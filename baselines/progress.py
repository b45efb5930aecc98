"""Progress of a long phase (training, an evaluation) that reads well on a terminal and in a log.

On a terminal: a tqdm bar on stderr. Anywhere else (stdout redirected to a file or a pipe): a
plain line on stdout every 10 % or 30 s, with the amount done, the elapsed time, an ETA and an
optional note, so a log shows how far the run got without carriage-return bars.
"""

from __future__ import annotations

import sys
import time

import numpy as np

#: the modes of :class:`Progress` (and of the scripts' ``--progress`` option)
PROGRESS = ("auto", "bar", "lines", "none")


def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of one phase towards ``total`` units.

    ``mode`` "bar": a tqdm bar on stderr; "lines": a plain line on stdout whenever another
    ``every_pct`` % is done or ``every_s`` seconds have passed, and one at the end; "none":
    nothing; "auto": "bar" when stdout is a terminal, else "lines". ``initial``: the amount
    already done before this process started (a resumed run; the ETA counts only what this
    process does). :meth:`update` takes the absolute amount done (``fractional``: shown to 0.1)
    and an optional callable giving a note (called only when shown).
    """

    def __init__(
        self,
        phase: str,
        total: int,
        unit: str,
        mode: str = "auto",
        fractional: bool = False,
        every_pct: float = 10.0,
        every_s: float = 30.0,
        initial: int = 0,
    ):
        if mode not in PROGRESS:
            raise ValueError(f"progress mode must be one of {PROGRESS}, got {mode!r}")
        if mode == "auto":
            mode = "bar" if sys.stdout.isatty() else "lines"
        self.phase, self.total, self.unit = phase, total, unit
        self.fmt = (lambda n: f"{n:.1f}".removesuffix(".0")) if fractional else "{:,}".format
        self.every, self.every_s = total * every_pct / 100.0, every_s
        self.start = self._last_t = time.perf_counter()
        self.initial = self.done = self._last_done = initial
        self._bar = None
        if mode == "bar":
            try:
                from tqdm import tqdm
            except ImportError:  # no tqdm: fall back on lines
                mode = "lines"
            else:
                fmt = "{l_bar}{bar}| {n:.1f}/{total} [{elapsed}<{remaining}{postfix}]"
                self._bar = tqdm(
                    total=total,
                    initial=initial,
                    desc=phase,
                    unit=unit,
                    dynamic_ncols=True,
                    bar_format=fmt if fractional else None,
                )
        self.mode = mode

    def update(self, done, note=None) -> None:
        done = min(done, self.total)
        if self._bar is not None:
            self._bar.update(done - self.done)
            now = time.perf_counter()
            if note is not None and now - self._last_t >= 1.0:
                self._bar.set_postfix_str(note(), refresh=False)
                self._last_t = now
        elif self.mode == "lines":
            now = time.perf_counter()
            if done - self._last_done >= self.every or now - self._last_t >= self.every_s:
                self._line(done, now, note)
        self.done = done

    def _line(self, done, now, note) -> None:
        elapsed = now - self.start
        pct = 100.0 * done / self.total if self.total else 100.0
        ran = done - self.initial
        eta = elapsed * (self.total - done) / ran if ran > 0 else float("nan")
        text = (
            f"[{self.phase}] {self.fmt(done)}/{self.fmt(self.total)} {self.unit} ({pct:.0f}%), "
            f"elapsed {_clock(elapsed)}, ETA {_clock(eta) if np.isfinite(eta) else '?'}"
        )
        print(text + (f", {note()}" if note is not None else ""), flush=True)
        self._last_done, self._last_t = done, now

    def close(self, note=None) -> float:
        """Finish the phase; returns its wall time in seconds."""
        now = time.perf_counter()
        if self._bar is not None:
            if note is not None:
                self._bar.set_postfix_str(note(), refresh=False)
            self._bar.close()
        elif self.mode == "lines" and self.done != self._last_done:
            self._line(self.done, now, note)
        return now - self.start
