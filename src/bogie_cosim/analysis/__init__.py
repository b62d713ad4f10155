"""Analysis on the core model: linear studies, verification against the core, FMU cross-check files."""
