"""The four native units: their slaves, traced variants and refused features."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bogie_core.wheelrail.wheelset import ProfileContactLaw
from bogieframe_fmu.bogieframe import BogieFrame
from carbody_fmu.carbody import CarBody
from driveunit_fmu.driveunit import DriveUnit
from wheelrail_fmu.wheelrail import PROFILE_PARAMETERS, WheelRail

from .export import NativeSpec, Refusal

#: Physical drive variants: swing rods ahead of or behind the joint, with or without the hollow-shaft
#: coupling, elastic (h > 0) or fixed to the frame (h = 0).
_PHYSICAL = [{"parameterization": "physical", "sigma": sigma, **kc, **h}
             for sigma in (1, -1) for kc in ({}, {"k_c": 0.0}) for h in ({}, {"h": 0.0})]



def placeholder_table(folder: Path) -> Path:
    """A law table for tracing the profile variant: its numbers are the runtime's input, never traced."""
    path = folder / "placeholder_contact_table.csv"
    columns = np.vstack([np.zeros((3, 3)), np.ones((6, 3))])
    ProfileContactLaw(np.array([-1e-3, 0.0, 1e-3]), columns, 1.0, 1.0, 1.0).to_csv(path)
    return path


SPECS: dict[str, NativeSpec] = {
    "WheelRail": NativeSpec(
        "WheelRail", WheelRail, speed_port="v", track=True,
        variants=[{"contact_model": "conicity"}, {"contact_model": "profile"}],
        runtime=("samples_per_wavelength", "sample_step_max_s"),
        # the generated track's parameters, refused below; the profiles, which the runtime takes as a law table
        # (contact_table)
        ignored=("seed", "wavelength_min_m", "wavelength_max_m", "track_length_m", "track_taper_m",
                 *PROFILE_PARAMETERS),
        placeholders={"contact_table": placeholder_table},
        profile=("contact_model", "profile", "conicity"),
        refusals=[
            Refusal("irregularity", "", "a generated irregularity is not computed by the native WheelRail; write "
                                        "the track with `bogie-cosim track` and give its CSV as track_file"),
            Refusal("creep_model", "linear", "the native WheelRail has linear creep only; use the pythonfmu "
                                             "WheelRail (fmus/WheelRail.fmu) for saturated creep"),
            Refusal("contact_model", ("conicity", "profile"), "expected 'conicity' or 'profile'"),
        ]),
    "BogieFrame": NativeSpec("BogieFrame", BogieFrame, variants=[{"n_axles": 2}, {"n_axles": 3}]),
    "DriveUnit": NativeSpec("DriveUnit", DriveUnit, variants=[{"parameterization": "modal"}, *_PHYSICAL]),
    "CarBody": NativeSpec("CarBody", CarBody),
}
