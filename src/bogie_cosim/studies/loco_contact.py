"""The wheel–rail contact model a locomotive study runs on: the scenario's conicity model or real profiles.

The shipped locomotive scenarios run the conicity model (λ_e = 0.13, a stand-in for the paper's worn JM3
profile). :class:`Contact` is the choice of the ``loco-*`` commands (``--contact``, ``--wheel-profile``) and
of the reproduce stages as typed scenario changes: ``parameters.contact_model`` and
``parameters.wheel_profile``, which set every WheelRail unit (docs/contact.md §8; the rail, its
inclination and the creep law stay at the unit's defaults unless ``--set`` changes them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bogie_core.wheelrail import settings

CONTACT_MODELS = settings.CONTACT_MODELS
CONICITY, PROFILE = CONTACT_MODELS
#: The wheel profile of the paper's §5 (docs/contact.md §1.2: the JM3 stand-in).
WORN_WHEEL = "JM3"


@dataclass(frozen=True)
class Contact:
    """A contact model (``conicity`` or ``profile``) and, for ``profile``, the wheel profile (a built-in
    name or a file)."""

    model: str = CONICITY
    wheel_profile: str = ""

    def __post_init__(self) -> None:
        if self.model not in settings.CONTACT_MODELS:
            raise ValueError(f"--contact {self.model}: expected {' or '.join(settings.CONTACT_MODELS)}")
        if self.wheel_profile and self.model != PROFILE:
            raise ValueError(f"--wheel-profile {self.wheel_profile}: only with --contact {PROFILE}")

    @property
    def wheel(self) -> str:
        """The wheel profile a profile contact runs (default: the worn one)."""
        return self.wheel_profile or WORN_WHEEL

    def changes(self) -> dict[str, Any]:
        """The scenario changes of this contact (none for the conicity model)."""
        if self.model == CONICITY:
            return {}
        return {f"parameters.{settings.CONTACT_MODEL}": PROFILE,
                f"parameters.{settings.PARAMETERS['wheel']}": self.wheel}

    def label(self) -> str:
        """E.g. "conicity" or "profile: JM3 on 60E1 1:40" (the rail and inclination at the unit's defaults)."""
        if self.model == CONICITY:
            return CONICITY
        rail = settings.ProfileSettings()
        return f"{PROFILE}: {Path(self.wheel).name} on {rail.rail} 1:{1.0 / rail.inclination:.4g}"


#: Both locomotives on the worn profile.
WORN = Contact(PROFILE, WORN_WHEEL)
