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

    def postfix(self, text: str) -> None:
        """Show ``text`` after the counts (e.g. 'ok 3, failed 1, remaining 12')."""
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=True)

    def write(self, text: str) -> None:
        """Print a line above the bar (to stderr)."""
        if self._bar is not None:
            self._bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
