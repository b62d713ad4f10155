"""DriveUnit FMU: a flexibly suspended drive unit (docs/model.md §5).

Modal parameterisation (f_y, ξ_y; §5a) or physical (swing rods, rubber
joint, lateral damper, hollow-shaft coupling; §5b). It integrates the drive
body and puts its suspension forces on the frame and, through the coupling,
on its wheelset. See fmus/README.md for the port table.
"""

from bogie_core import parameters, units
from bogie_core.numeric import PLAIN, Numbers
from bogie_fmu_base.unit_slave import UnitSlave

#: The drive's parameters per parameterisation (the core's tuples, shared with the application).
MODAL_FIELDS, PHYSICAL_FIELDS = parameters.MODAL_DRIVE_FIELDS, parameters.PHYSICAL_DRIVE_FIELDS


class DriveUnit(UnitSlave):
    """A drive unit on the bogie frame, modal or physical parameterisation."""

    description = "Flexibly suspended drive unit: swing rods, rubber joint, lateral damper, hollow-shaft coupling"
    author = "bogie-cosim"
    version = "0.2.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        settings = parameters.DRIVE_SETTINGS
        self.string_parameter("parameterization", settings["parameterization"],
                              "'modal' (f_y, xi_y) or 'physical' (h, l, ..., k_c)")
        self.parameter("x", settings["x"], "m", "longitudinal position of the drive's axle ahead of the bogie centre")
        self.dataclass_parameters(parameters.ModalDrive, MODAL_FIELDS)
        self.dataclass_parameters(parameters.PhysicalDrive, PHYSICAL_FIELDS, " (physical; defaults: Table 2 drive A)")
        self.integer_parameter("sigma", settings["sigma"],
                               "+1: swing rods ahead of the rubber joint, -1: behind (physical)")
        self.initial_state_parameters("the drive's centre of mass")
        docs_port = units.DriveUnitModel.DOCS
        self.inputs(units.DriveUnitModel.INPUTS, lambda n: units.describe_port(n, docs_port))
        self.outputs(units.DriveUnitModel.OUTPUTS, lambda n: units.describe_port(n, docs_port))
        self.input_timing_parameter()

    def build_unit(self, numbers: Numbers = PLAIN):
        values = self.values_of((*MODAL_FIELDS, *PHYSICAL_FIELDS, "sigma"))
        drive = parameters.drive_from_values(self.value("parameterization"), values)
        unit = units.DriveUnitModel(drive, self.value("x"), numbers)
        unit.initial_state(*self.initial_state())
        return unit
