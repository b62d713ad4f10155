"""WheelRail FMU: one wheelset running on track (MODEL.md §3).

The wheelset body with its wheel–rail contact (linear creep, gravitational
stiffness, unilateral flange) and its primary suspension to the frame, whose
attachment kinematics come in through the ports. See fmus/README.md for the
port table and how to connect it.
"""

from bogie_core import parameters, units
from bogie_core.limits import derailment
from bogie_core.track import Track, read_track_csv
from bogie_fmu_base.slave import UnitSlave

#: BogieParams fields that belong to a wheelset on track and its primary suspension.
WHEELSET_FIELDS = ("m_w", "I_w", "k_px", "k_py", "c_px", "c_py", "l_1", "l_0", "r_0", "lambda_e",
                   "f_xi", "f_eta", "k_gy", "k_gpsi", "k_r", "delta", "c_r")


class WheelRail(UnitSlave):
    """A wheelset on track with wheel–rail contact and primary suspension."""

    description = "Wheelset on track: creep, gravitational stiffness, flange contact, primary suspension"
    author = "bogie-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        docs = parameters.describe(parameters.BogieParams)
        defaults = parameters.BogieParams()
        self.parameter("x", 1.25, "m", "longitudinal position of the axle ahead of the bogie centre")
        for name in WHEELSET_FIELDS:
            unit, doc = docs[name]
            self.parameter(name, getattr(defaults, name), unit, doc)
        self.parameter("y0", 0.0, "m", "initial lateral displacement of the wheelset")
        self.parameter("psi0", 0.0, "rad", "initial yaw angle of the wheelset")
        self.parameter("vy0", 0.0, "m/s", "initial lateral velocity of the wheelset")
        self.parameter("vpsi0", 0.0, "rad/s", "initial yaw rate of the wheelset")
        self.string_parameter("track_file", "", "CSV of track alignment (distance_m, alignment_m); "
                                                "empty: ideal track")
        docs_port = units.WheelsetUnit.DOCS
        self.inputs(units.WheelsetUnit.INPUTS, lambda n: units.describe_port(n, docs_port), start={"v": 55.0})
        self.outputs(units.WheelsetUnit.OUTPUTS, lambda n: units.describe_port(n, docs_port))

    def build_unit(self):
        p = parameters.BogieParams(**{name: self.value(name) for name in WHEELSET_FIELDS})
        path = self.value("track_file")
        try:
            track = read_track_csv(path) if path else Track()
        except (OSError, ValueError) as e:
            raise parameters.ParameterError("track_file", path, f"a readable track CSV ({e})") from None
        unit = units.WheelsetUnit(p, self.value("x"), track)
        unit.initial_state(self.value("y0"), self.value("psi0"), self.value("vy0"), self.value("vpsi0"))
        self._delta = p.delta
        return unit

    def violation(self, out):
        """Beyond the body bounds, or derailed (flange climbed: |y - y_track| > delta + flange height)."""
        index = self._out_index
        return super().violation(out) or derailment(out[index["y"]] - out[index["y_track"]], self._delta)
