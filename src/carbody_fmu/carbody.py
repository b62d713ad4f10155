"""CarBody FMU: a rigid car body in lateral and yaw on two bogies (the paper's §5 locomotive).

It takes the secondary suspension force and moment of each BogieFrame at its
pivot (``carbody.F``, ``carbody.M`` with their rates) and returns its motion
at each pivot (``pivotk.y`` and ``psi`` as Taylor triples), which the frames
take as ``carbody.y`` / ``carbody.psi``. See docs/locomotive.md.
"""

from bogie_core import locomotive, parameters, units
from bogie_fmu_base.slave import UnitSlave

#: CarBodyParams fields (all of them).
CARBODY_FIELDS = ("m_c", "I_c", "x_pivot1", "x_pivot2")


class CarBody(UnitSlave):
    """A rigid car body in lateral and yaw carried on two bogies through the secondary suspension."""

    description = "Rigid car body in lateral and yaw on two bogies (secondary suspension forces in)"
    author = "bogie-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        docs = parameters.describe(locomotive.CarBodyParams)
        defaults = locomotive.CarBodyParams()
        for name in CARBODY_FIELDS:
            unit, doc = docs[name]
            self.parameter(name, getattr(defaults, name), unit, doc)
        self.parameter("y0", 0.0, "m", "initial lateral displacement of the car body's centre of mass")
        self.parameter("psi0", 0.0, "rad", "initial yaw angle of the car body")
        self.parameter("vy0", 0.0, "m/s", "initial lateral velocity of the car body")
        self.parameter("vpsi0", 0.0, "rad/s", "initial yaw rate of the car body")
        docs_port = units.CarBodyUnit.DOCS
        self.inputs(units.CarBodyUnit.INPUTS, lambda n: units.describe_port(n, docs_port))
        self.outputs(units.CarBodyUnit.OUTPUTS, lambda n: units.describe_port(n, docs_port))

    def build_unit(self):
        p = locomotive.CarBodyParams(**{name: self.value(name) for name in CARBODY_FIELDS})
        unit = units.CarBodyUnit(p.m_c, p.I_c, p.pivots)
        unit.initial_state(self.value("y0"), self.value("psi0"), self.value("vy0"), self.value("vpsi0"))
        return unit
