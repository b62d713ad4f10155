"""Start values and the h = 0 lumping read from the core (issue 17): the core's defaults of the BogieFrame
and DriveUnit are the FMUs' own, and a scenario's values over them are what the master sets, so
:func:`rigid_drive_changes` needs no Simulation. The reference is the master with the FMUs loaded."""

import pytest

from bogie_core.locomotive import frame_name, lumped_frame
from bogie_core.parameters import PhysicalDrive, drive_parameter_defaults, frame_parameter_defaults
from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.core_model import locomotive_params_of, rigid_drive_changes, start_values
from orchestrator.execution import Simulation


@pytest.mark.parametrize("changes", [{"parameters.h": 0.0},
                                     {"parameters.h": 0.0, "instances.drive_5.parameters.h": 0.3,
                                      "instances.frame_1.parameters.I_f": 3e4, "instances.frame_2.parameters.I_f": 3e4,
                                      "parameters.sigma": -1},
                                     {"parameters.h": 0.2}])
def test_start_values_and_lumping_match_the_master(scenarios, fmu_dir, changes):
    scenario = load_scenario(scenarios / "locomotive1.toml", fmu_dir=fmu_dir, changes=changes)
    with Simulation(scenario.system) as sim:
        for name, defaults in [(f"frame_{j}", frame_parameter_defaults()) for j in (1, 2)] + \
                               [(f"drive_{k}", drive_parameter_defaults()) for k in range(1, 7)]:
            assert set(defaults) <= set(sim.slaves[name].model.names("parameter"))
            core = start_values(scenario, name, defaults)
            assert core == {k: sim.start_value(name, k) for k in defaults}, name
        loco = locomotive_params_of(sim)
    expected = {}
    for j in (1, 2):
        drives = loco.bogie_drives(j)
        if any(isinstance(d, PhysicalDrive) and d.rigid for d in drives):
            rf = lumped_frame(loco.bogie, loco.x_axles, drives)
            expected |= {f"instances.{frame_name(j)}.parameters.m_f": rf.mass,
                         f"instances.{frame_name(j)}.parameters.I_f": rf.inertia,
                         f"instances.{frame_name(j)}.parameters.x_cm": rf.x_cm}
    got = rigid_drive_changes(scenario)
    assert got == expected
    assert bool(got) == (changes["parameters.h"] == 0.0)
