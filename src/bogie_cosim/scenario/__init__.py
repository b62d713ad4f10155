"""Scenarios: a system description plus bogie sections (load, drives, SSP archives, required ports).

``from bogie_cosim.scenario import load_scenario`` is the public entry point (:mod:`.load`).
"""

from .load import Scenario, load_scenario, merge, read_with_includes

__all__ = ["Scenario", "load_scenario", "merge", "read_with_includes"]
