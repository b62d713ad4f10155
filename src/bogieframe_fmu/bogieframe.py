"""BogieFrame FMU: the bogie frame with primary and secondary suspension (MODEL.md §4).

Two or three axles at configurable positions; the secondary suspension acts
relative to the car body's kinematics inputs (zero: car body fixed). See
fmus/README.md for the port table.
"""

from bogie_core import parameters, units
from bogie_fmu_base.slave import UnitSlave

#: BogieParams fields of the frame and its suspensions.
FRAME_FIELDS = ("m_f", "I_f", "k_px", "k_py", "c_px", "c_py", "l_1", "k_sx", "k_sy", "c_sx", "c_sy", "l_2")


class BogieFrame(UnitSlave):
    """The bogie frame with primary and secondary suspension, 2 or 3 axles."""

    description = "Bogie frame in lateral and yaw with primary and secondary suspension"
    author = "bogie-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        docs = parameters.describe(parameters.BogieParams)
        defaults = parameters.BogieParams()
        for name in FRAME_FIELDS:
            unit, doc = docs[name]
            self.parameter(name, getattr(defaults, name), unit, doc)
        self.parameter("x_cm", 0.0, "m", "longitudinal position of the frame's centre of mass ahead of the bogie "
                                        "centre (m_f, I_f refer to it; non-zero with drives lumped into the frame)")
        self.integer_parameter("n_axles", 2, "number of axles (2 or 3)")
        for k, x in enumerate((defaults.b, -defaults.b, 0.0), start=1):
            self.parameter(f"x_axle{k}", x, "m", f"longitudinal position of axle {k} ahead of the bogie centre")
        self.parameter("y0", 0.0, "m", "initial lateral displacement of the frame at the bogie centre")
        self.parameter("psi0", 0.0, "rad", "initial yaw angle of the frame")
        self.parameter("vy0", 0.0, "m/s", "initial lateral velocity of the frame")
        self.parameter("vpsi0", 0.0, "rad/s", "initial yaw rate of the frame")
        docs_port = units.FrameUnit.DOCS
        self.inputs(units.FrameUnit.INPUTS, lambda n: units.describe_port(n, docs_port))
        self.outputs(units.FrameUnit.OUTPUTS, lambda n: units.describe_port(n, docs_port))

    def build_unit(self):
        p = parameters.BogieParams(**{name: self.value(name) for name in FRAME_FIELDS})
        n = self.value("n_axles")
        if n not in (2, 3):
            raise parameters.ParameterError("n_axles", n, "2 or 3")
        unit = units.FrameUnit(p, [self.value(f"x_axle{k}") for k in range(1, n + 1)], x_cm=self.value("x_cm"))
        unit.initial_state(self.value("y0"), self.value("psi0"), self.value("vy0"), self.value("vpsi0"))
        return unit
