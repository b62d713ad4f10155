"""WheelRail FMU: one wheelset running on track (docs/model.md §3).

The wheelset body with its wheel–rail contact (``contact_model = "conicity"``:
linear creep, gravitational stiffness, unilateral flange; or ``"profile"``: the
profile contact law of real wheel and rail profiles, docs/contact.md §8) and its
primary suspension to the frame, whose attachment kinematics come in through the ports. The track is ideal, generated
from a named irregularity spectrum and a seed (docs/model.md §9), or read from a CSV
file; the axle at x sees it at s = x + ∫v dt. Creep saturation is optional.
See fmus/README.md for the port table and how to connect it.
"""


from pythonfmu.enums import Fmi2Status

from bogie_core import irregularity, parameters, resource_files, saturation, units
from bogie_core.limits import derailment
from bogie_core.numeric import PLAIN, Numbers

# imported at load, not when first used: a later instance in the same process may find the first
# instance's extracted resources gone (scipy, which they use, loads on first use)
from bogie_core.wheelrail import geometry, profile_files, profiles, settings, wheelset, worn  # noqa: F401 - worn: JM3
from bogie_fmu_base.unit_slave import UnitSlave

#: BogieParams fields that belong to a wheelset on track and its primary suspension (the core's tuple).
WHEELSET_FIELDS = parameters.WHEELSET_FIELDS
#: Contact models of the unit.
CONTACT_MODELS = settings.CONTACT_MODELS
#: Parameters of the profile contact model only (the native WheelRail takes them in its law table).
PROFILE_PARAMETERS = ("rail_inclination", "gauge_m", "flange_back_m")


class WheelRail(UnitSlave):
    """A wheelset on track with wheel–rail contact and primary suspension."""

    description = "Wheelset on track: creep, gravitational stiffness, flange contact, primary suspension"
    author = "bogie-cosim"
    version = "0.3.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("x", parameters.WHEELSET_POSITION["x"], "m",
                       "longitudinal position of the axle ahead of the bogie centre")
        self.dataclass_parameters(parameters.BogieParams, WHEELSET_FIELDS)
        self.initial_state_parameters("the wheelset")
        self.string_parameter("track_file", "", "CSV of track alignment (distance_m, alignment_m); "
                                                "empty: ideal track or the generated irregularity")
        self.string_parameter("irregularity", "", "alignment spectrum of a generated track: FRA1..FRA6 (AAR1..AAR6), "
                                                  "DB-low, DB-high; empty: ideal track or track_file")
        self.integer_parameter("seed", 1, "seed of the random phases of the generated track")
        self.parameter("wavelength_min_m", irregularity.WAVELENGTH_MIN, "m",
                       "shortest wavelength of the generated track")
        self.parameter("wavelength_max_m", irregularity.WAVELENGTH_MAX, "m",
                       "longest wavelength of the generated track")
        self.parameter("track_length_m", 1000.0, "m", "length of the generated track from s = 0 (ideal beyond)")
        self.parameter("track_taper_m", irregularity.TAPER, "m",
                       "raised-cosine fade-in and fade-out at both ends of the generated track")
        self.parameter("track_fade_in_m", 0.0, "m",
                       "raised-cosine fade-in and fade-out at both ends of a track file (0: the file as it is)")
        self.string_parameter("creep_model", "linear", "'linear' (docs/model.md §3, default) or 'shen-hedrick-elkins' "
                                                       "(saturated creep, integrated by Runge-Kutta substeps)")
        self.parameter("mu", saturation.MU, "1", "friction coefficient of the saturated creep model and of the "
                                                 "profile contact model's Polach creep")
        default = settings.ProfileSettings()
        self.string_parameter("contact_model", "conicity",
                              "'conicity' (docs/model.md §3, default) or 'profile' (the profile contact law of "
                              "wheel_profile on rail_profile, docs/contact.md §8, integrated by an exponential "
                              "integrator)")
        self.string_parameter("wheel_profile", default.wheel, "profile contact model: wheel profile S1002, JM3 or a "
                                                              "file (.csv, .prw)")
        self.string_parameter("rail_profile", default.rail,
                              "profile contact model: rail profile 60E1 or a file (.csv, .prr)")
        self.parameter("rail_inclination", default.inclination, "1", "profile contact model: rail inclination as a "
                                                                     "slope (1:40 = 0.025)")
        self.parameter("gauge_m", default.gauge, "m",
                       "profile contact model: track gauge, 14 mm below the running surface")
        self.parameter("flange_back_m", default.flange_back, "m", "profile contact model: flange-back distance")
        self.string_parameter("contact_table", default.table, "profile contact model: a contact_geometry.csv "
                                                              "(bogie-cosim contact) instead of the profiles; the "
                                                              "creep coefficients are then f_xi, f_eta")
        self.string_parameter("profile_creep", default.creep, "profile contact model: 'polach' (Hertz-Kalker "
                                                              "coefficients, friction mu) or 'linear' (f_xi, f_eta)")
        self.parameter("rk4_step_s", units.WheelsetUnit.RK4_STEP, "s",
                       "longest Runge-Kutta substep of the saturated creep model")
        self.integer_parameter("samples_per_wavelength", units.WheelsetUnit.SAMPLES_PER_WAVELENGTH,
                               "sub-steps per shortest track wavelength: a step is done as ceil(h/D) sub-steps, "
                               "D = min(wavelength_min/(samples_per_wavelength v), sample_step_max_s)")
        self.parameter("sample_step_max_s", units.WheelsetUnit.SAMPLE_STEP_MAX, "s",
                       "longest sub-step (the extremes of H, y, y_r and the 20 Hz low-pass of H are "
                       "computed on the sub-steps; fmus/README.md)")
        docs_port = units.WheelsetUnit.DOCS
        self.inputs(units.WheelsetUnit.INPUTS, lambda n: units.describe_port(n, docs_port), start={"v": 55.0})
        self.outputs(units.WheelsetUnit.OUTPUTS, lambda n: units.describe_port(n, docs_port))
        self.input_timing_parameter()

    def build_unit(self, numbers: Numbers = PLAIN):
        p = parameters.BogieParams(**self.values_of(WHEELSET_FIELDS))
        try:
            track = irregularity.track_from_parameters(
                self.value("irregularity"), self.file_value("track_file"), self.value("seed"),
                self.value("track_length_m"), self.value("wavelength_min_m"), self.value("wavelength_max_m"),
                self.value("track_taper_m"), self.value("track_fade_in_m"))
        except OSError as e:
            raise parameters.ParameterError("track_file", self.value("track_file"),
                                            f"a readable track CSV ({e.strerror})") from None
        if self.value("track_file"):
            warning = irregularity.jump_warning(track, p.f_eta, p.P_0)
            if warning:
                self.log(f"{self.value('track_file')}: {warning}".replace("%", "%%"), Fmi2Status.warning)
        law = saturation.creep_law(self.value("creep_model"), self.value("mu"), p.P_0)
        model = self.value("contact_model")
        if model not in CONTACT_MODELS:
            raise parameters.ParameterError("contact_model", model, " or ".join(repr(m) for m in CONTACT_MODELS))
        if model == "conicity":
            unit = units.WheelsetUnit(p, self.value("x"), track, law, self.value("rk4_step_s"),
                                      self.value("samples_per_wavelength"), self.value("sample_step_max_s"), numbers)
        else:
            if law is not None:
                raise parameters.ParameterError("creep_model", self.value("creep_model"),
                                                "'linear' with contact_model = 'profile' (its creep is profile_creep)")
            chosen = settings.settings_of({name: self.file_value(name) for name in settings.PARAMETERS.values()})
            profile = settings.profile_law(chosen, p.P_0, p.r_0, p.l_0, p.f_xi, p.f_eta)
            unit = units.WheelsetUnit(p, self.value("x"), track, None, self.value("rk4_step_s"),
                                      self.value("samples_per_wavelength"), self.value("sample_step_max_s"), numbers,
                                      profile=profile)
        unit.initial_state(*self.initial_state())
        self._delta = p.delta
        return unit

    def file_value(self, name: str):
        """The value of parameter ``name``; for a file parameter the file it names, a resource reference
        resolved against this FMU's resources folder (:func:`bogie_core.resource_files.resolve`)."""
        value = self.value(name)
        return resource_files.resolve(name, value, self.resources) if name in resource_files.FILE_PARAMETERS \
            else value

    def violation(self, out):
        """Beyond the body bounds, or derailed (flange climbed: |y - y_track| > delta + flange height)."""
        index = self._out_index
        return super().violation(out) or derailment(out[index["y"]] - out[index["y_track"]], self._delta)
