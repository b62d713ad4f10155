"""Progress bars (tqdm), shown only on a terminal unless forced."""

from __future__ import annotations

import sys


class ProgressBar:
    """A tqdm bar over ``total`` units; ``update(done, total)`` sets the count."""

    def __init__(self, total: int, desc: str, enabled: bool = True, unit: str = "step") -> None:
        self._bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, unit=unit, leave=False, dynamic_ncols=True)

    def update(self, done: int, total: int) -> None:
        if self._bar is not None:
            self._bar.n = done
            self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
