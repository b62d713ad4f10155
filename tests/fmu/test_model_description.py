"""FMI quality of the built FMUs: units, descriptions, capabilities (fmpy validate: test_fmu_files.py)."""

import pytest
from fmpy import read_model_description

from bogie_fmu_base.build import FMUS

MODELS = list(FMUS)


@pytest.mark.parametrize("model", MODELS)
def test_units_descriptions_and_capabilities(fmu_dir, model):
    md = read_model_description(str(fmu_dir / f"{model}.fmu"))
    cs = md.coSimulation
    assert cs.modelIdentifier == model
    assert cs.needsExecutionTool is False
    assert cs.canGetAndSetFMUstate is True and cs.canSerializeFMUstate is True
    assert cs.canBeInstantiatedOnlyOncePerProcess is False
    assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) > 0
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, f"{v.name} has no description"
        if v.type == "Real":
            assert v.unit in units, f"{v.name} has no declared unit"
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert {u.variable.name for u in md.initialUnknowns} == outputs
