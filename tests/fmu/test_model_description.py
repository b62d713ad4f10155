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


def _schema():
    import os

    import fmpy
    from lxml import etree

    return etree.XMLSchema(etree.parse(os.path.join(os.path.dirname(fmpy.__file__), "schema", "fmi2",
                                                    "fmi2ModelDescription.xsd")))


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
@pytest.mark.parametrize("model", MODELS)
def test_model_description_is_schema_valid_with_a_strict_model_structure(fmu_dir, native_dir, kind, model):
    """modelDescription.xml of both kinds against the FMI 2.0 XSD that fmpy ships; ModelStructure as a strict
    importer reads it: Outputs lists every output in variable order, InitialUnknowns exactly the outputs
    with initial approx/calculated and the calculated parameters (FMI 2.0 §2.2.8); every unit is defined."""
    import zipfile

    from lxml import etree

    fmu = (fmu_dir if kind == "pythonfmu" else native_dir) / f"{model}.fmu"
    if not fmu.is_file():
        pytest.skip(f"no {kind} {model}.fmu")
    doc = etree.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    schema = _schema()
    assert schema.validate(doc), [str(e) for e in schema.error_log][:5]
    variables = doc.find("ModelVariables").findall("ScalarVariable")
    outputs = [k for k, v in enumerate(variables, start=1) if v.get("causality") == "output"]
    initial = [k for k, v in enumerate(variables, start=1)
               if (v.get("causality") == "output" and v.get("initial") in (None, "approx", "calculated"))
               or v.get("causality") == "calculatedParameter"]
    structure = doc.find("ModelStructure")
    assert [int(u.get("index")) for u in structure.find("Outputs")] == outputs
    assert sorted(int(u.get("index")) for u in structure.find("InitialUnknowns")) == initial
    defined = {u.get("name") for u in doc.find("UnitDefinitions")}
    used = {t.get("unit") for v in variables for t in v if t.get("unit")}
    assert used <= defined, used - defined
