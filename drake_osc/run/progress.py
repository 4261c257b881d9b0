"""Progress of a simulation on stderr: a tqdm bar on a terminal, plain lines
otherwise.

    reporter = SimulationProgress(duration_s, label="ch4_roc")
    reporter(t, duration)      # from runner.simulate, every check period
    reporter.close()

The bar counts simulated seconds and shows the real-time factor; tqdm
estimates the time left. Without a terminal (CI, a log file) it prints a line
every 10 % of the run: simulated time, real-time factor, time left.
"""

import sys
import time

from tqdm import tqdm


class SimulationProgress:
    """Callable progress(t, duration) for runner.simulate."""

    def __init__(self, duration, *, label="", stream=None, terminal=None):
        self._stream = sys.stderr if stream is None else stream
        is_terminal = (self._stream.isatty() if terminal is None else terminal)
        self._duration = float(duration)
        self._label = label
        self._start = time.perf_counter()
        self._next_line = 0.0
        self._bar = (tqdm(total=self._duration, unit="s", unit_scale=False,
                          desc=label or "simulating", file=self._stream,
                          bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                                     "{n:.2f}/{total:.2f} s [{elapsed}<"
                                     "{remaining}{postfix}]",
                          dynamic_ncols=True, leave=False)
                     if is_terminal else None)

    def __call__(self, t, duration):
        wall = time.perf_counter() - self._start
        factor = t / wall if wall > 0 else float("inf")
        if self._bar is not None:
            self._bar.update(t - self._bar.n)
            self._bar.set_postfix_str(f"real-time factor {factor:.2f}",
                                      refresh=False)
            return
        if t + 1e-12 < self._next_line and t < duration:
            return
        self._next_line = t + self._duration / 10.0
        left = (duration - t) / factor if factor > 0 else float("inf")
        head = f"drake-osc: [{self._label}] " if self._label else "drake-osc: "
        print(f"{head}t = {t:.2f} / {duration:.2f} s, real-time factor "
              f"{factor:.2f}, about {left:.0f} s left", file=self._stream,
              flush=True)

    def close(self):
        if self._bar is not None:
            self._bar.close()
