"""Manipulators: what changes inputs during a run, as libcosim's manipulators do.

A manipulator names the unconnected inputs it drives with a glob ``target``
("<instance>.<input>"); the wiring reserves a signal for each matching input.
The protocol is :class:`orchestrator.interfaces.Manipulator` (importable from here too).
Before the run :meth:`Manipulator.start` gets the :class:`~orchestrator.wiring.SignalLayout`
and the indices of its signals; before every macro step from t_n,
:meth:`Manipulator.before_step` may write new values into them (typed values
encoded as the layout says: :func:`orchestrator.vartypes.encode`).
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError
from .interfaces import Manipulator
from .system import ScheduledChangeSpec
from .vartypes import encode, kind, value_refusal

__all__ = ["Manipulator", "ScheduledChange"]


class ScheduledChange:
    """A ramp or step of the system file (:class:`orchestrator.system.ScheduledChangeSpec`) as a manipulator."""

    def __init__(self, spec: ScheduledChangeSpec, key: str = "manipulators") -> None:
        self.spec, self.key = spec, key
        self.target = spec.target

    def start(self, layout, indices: list[int]) -> None:
        """Check the values against every target's type and encode a step's value once (an
        Enumeration's item name as its value)."""
        self._idx = np.array(indices, dtype=np.intp)
        spec = self.spec
        to_values = [self._item_value(layout, k, spec.to_value) for k in indices]
        for k in indices:
            var_type = layout.types[k]
            if spec.kind == "ramp" and kind(var_type) != "float":
                raise ConfigError(f"{self.key}.type", f"{layout.names[k]} is {var_type}: a ramp needs a "
                                                      "Real (float) input; use a step")
            for field in ("from_value", "to_value"):
                value = getattr(spec, field) if field == "from_value" else to_values[indices.index(k)]
                why = value_refusal(var_type, value)
                if why is not None and not (field == "from_value" and spec.kind == "step"):
                    raise ConfigError(f"{self.key}.{field}", f"{layout.names[k]} is {var_type}: {why}")
        self._ramp = spec.kind == "ramp" and spec.duration > 0
        if not self._ramp:
            self._encoded = np.array([encode(layout.types[k], v, layout.codes) for k, v in zip(indices, to_values)])

    def _item_value(self, layout, k: int, value):
        """``value`` for signal ``k``: an Enumeration's item name as its value (else unchanged)."""
        if layout.types[k] != "Enumeration" or not isinstance(value, str):
            return value
        items = getattr(layout, "items", {}).get(k, {})
        if value not in items:
            raise ConfigError(f"{self.key}.to_value", f"{layout.names[k]} is Enumeration: expected an integer or "
                                                      f"an item name ({', '.join(items) or 'none declared'}), "
                                                      f"got {value!r}")
        return items[value]

    def quiet_until(self, n: int, t_of) -> int | None:
        """The first tick after ``n`` whose :meth:`before_step` may write other values than tick n's
        (``t_of(m)`` is tick m's time, s), or None if none will: the compiled loop runs the ticks
        between without calling it. Before the start that is the first tick at or after it; during a
        ramp the next tick; after a step or a ramp's end the values stay the same."""
        spec = self.spec
        if t_of(n) >= spec.start:
            return n + 1 if self._ramp and t_of(n) < spec.start + spec.duration else None
        m = max(n + 1, int((spec.start - t_of(0)) / (t_of(1) - t_of(0))) - 1)
        while m - 1 > n and t_of(m - 1) >= spec.start:
            m -= 1
        while t_of(m) < spec.start:
            m += 1
        return m

    def block_values(self, n: int, end: int, t_of) -> np.ndarray | None:
        """The values :meth:`before_step` writes into its signals before each tick n .. end - 1, as
        rows of a float64 array (the compiled loop writes them itself), where it writes at each of
        them: during a ramp (after its end, its final value); None before the ramp's start and once
        it has ended (where :meth:`quiet_until` lets the block run on)."""
        spec = self.spec
        if not self._ramp or not spec.start <= t_of(n) < spec.start + spec.duration:
            return None
        t = np.array([t_of(m) for m in range(n, end)])
        ramping = t < spec.start + spec.duration
        values = np.where(ramping, spec.from_value + (spec.to_value - spec.from_value) * (t - spec.start)
                          / spec.duration, spec.to_value)  # ScheduledChangeSpec.value's arithmetic
        return np.ascontiguousarray(np.broadcast_to(values[:, None], (t.size, self._idx.size)), dtype=np.float64)

    def before_step(self, n: int, t: float, signals: np.ndarray) -> None:
        spec = self.spec
        if t < spec.start:
            return
        if self._ramp:
            signals[self._idx] = spec.value(t)
        else:
            signals[self._idx] = self._encoded
