"""The co-simulation units of the bogie and the locomotive, as pure-numpy steppers.

Each unit integrates its own bodies (one row block of the monolithic model,
:mod:`bogie_core.partition`) and exchanges with its neighbours:

* kinematics as Taylor triples (value, first and second time derivative) at
  the step start: the neighbour's motion over the step is that quadratic;
* forces as pairs (value, rate): linear over the step.

The FMU slaves are thin wrappers around these classes, and tests call them
directly to compare with the FMUs. Port vectors are flat sequences whose
layout is given by each class's ``INPUTS``/``OUTPUTS`` names, which are the
FMU variable names.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .assessment import DistanceWindowMean, ExactLowPass
from .bogie import drive_elements, primary_elements, secondary_elements, wheelset_elements
from .macro_step import CACHE_SIZE as MACRO_CACHE_SIZE
from .macro_step import MacroStep, substep_extrema
from .multibody import Body, Contact, ForceInput, Model
from .numeric import PLAIN, Numbers
from .parameters import V_MIN, BogieParams, Drive, check_speed
from .parameters import real as _real
from .partition import BlockStepper, Layout, Region, StepError, grid_speed, shift_inputs
from .saturation import CreepSaturation
from .track import Track

if TYPE_CHECKING:
    from .wheelrail.wheelset import ProfileContactLaw

#: Integrators of the wheelset unit with the profile contact law: "exponential" (ETD2RK on the exact
#: linear part with the law's Jacobian at the centre, :meth:`BlockStepper.step_exponential`) or "rk4"
#: (classical Runge–Kutta sub-steps of at most ``rk4_step``, :meth:`BlockStepper.step_nonlinear`).
PROFILE_INTEGRATORS = ("exponential", "rk4")


def extrema(names: Sequence[str]) -> list[str]:
    """Port names of the extremes over a step of each output in ``names``: ``x_max``, ``x_min``."""
    return [f"{n}_{e}" for n in names for e in ("max", "min")]


def kin(name: str) -> list[str]:
    """Port names of a kinematic triple: ``name``, ``der(name)``, ``der(name,2)``."""
    return [name, f"der({name})", f"der({name},2)"]


def rate(name: str) -> list[str]:
    """Port names of a force with its rate: ``name``, ``der(name)``."""
    return [name, f"der({name})"]


_DERIVED = {0: "", 1: "/s", 2: "/s2"}


def split_der(name: str) -> tuple[str, int]:
    """('x', k) for the structured names ``x``, ``der(x)`` and ``der(x,k)``."""
    if name.startswith("der(") and name.endswith(")"):
        inner = name[4:-1]
        base, _, order = inner.partition(",")
        return base, int(order) if order else 1
    return name, 0


def describe_port(name: str, docs: dict[str, tuple[str, str]]) -> tuple[str, str]:
    """(unit, description) of a port, deriving both for ``der(...)`` names from ``docs``."""
    base, k = split_der(name)
    for end, word in (("_max", "largest"), ("_min", "smallest")):
        if base.endswith(end) and base not in docs and base[:-4] in docs:
            unit, doc = docs[base[:-4]]
            return unit, f"{word} value over the last communication step of the {doc}"
    unit, doc = docs[base]
    if k == 0:
        return unit, doc
    prefix = "time derivative of" if k == 1 else "second time derivative of"
    return unit + _DERIVED[k], f"{prefix} {doc}"


class _Basis:
    """Builds output rows over a block's basis (see :mod:`bogie_core.partition`)."""

    def __init__(self, model: Model, lay: Layout) -> None:
        self.model, self.lay = model, lay

    def e(self, part: str, i: int = 0) -> np.ndarray:
        row = self.model.numbers.zeros(self.lay.n_basis)
        row[self.lay.b(part).start + i] = 1.0
        return row

    def point(self, body_index: int, dx: float, order: int) -> np.ndarray:
        """Lateral motion (order 0, 1, 2) of an own body's point dx ahead of its centre."""
        part = ("q", "qd", "qdd")[order]
        return self.e(part, 2 * body_index) + dx * self.e(part, 2 * body_index + 1)

    def reaction(self, body: str, v: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows (2, n_basis) of the force/moment on ``body`` and of their rates."""
        m, lay = self.model, self.lay
        i = 2 * m._index[body]
        K = m._K_all[i:i + 2]
        C = m._C_all[i:i + 2] + m._C1_all[i:i + 2] / v
        n = m.n
        f = m.numbers.zeros((2, lay.n_basis))
        df = m.numbers.zeros((2, lay.n_basis))
        for target, (pos, vel) in ((f, (("q", "u"), ("qd", "ud"))), (df, (("qd", "ud"), ("qdd", "udd")))):
            target[:, lay.b(pos[0])] -= K[:, :n]
            target[:, lay.b(pos[1])] -= K[:, n:]
            target[:, lay.b(vel[0])] -= C[:, :n]
            target[:, lay.b(vel[1])] -= C[:, n:]
        return f, df


@dataclass(frozen=True, eq=False)
class InStepAssessment:
    """What a unit computes within a step besides its linear outputs (fmus/README.md, "In-step extrema").

    ``tracked``: the indices into ``LINEAR`` of the outputs whose extremes over each step are outputs
    too (``x_max``, ``x_min``). Units that step in sub-steps (:class:`WheelsetUnit`) re-expand their
    ports about each sub-step start with ``port_shift`` (n_ports × n_ports: ports(τ) = ports + τ (D ports
    + τ/2 D² ports)) and low-pass H at 20 Hz: ``lowpass`` is the filter's augmented matrix (9 × 9,
    :class:`~bogie_core.assessment.ExactLowPass`), ``window`` (m) the length of its sliding mean.
    """

    tracked: tuple[int, ...]
    substeps: bool = False
    port_shift: np.ndarray | None = None
    lowpass: np.ndarray | None = None
    window: float = 0.0


class _Unit:
    """Common state handling around a :class:`BlockStepper`: state, inputs, outputs.

    Subclasses define ``output_matrix`` and the map from their input vector
    ``ext`` = [ports (INPUTS order), internal inputs, 1] to the stepper's x_in.
    """

    INPUTS: list[str] = []
    #: outputs of the output matrix (linear in the state and inputs)
    LINEAR: list[str] = []
    #: linear outputs whose extremes over each step are outputs too (``x_max``, ``x_min``)
    TRACKED: tuple[str, ...] = ()
    OUTPUTS: list[str] = []
    DOCS: dict[str, tuple[str, str]] = {}

    def __init__(self, model: Model, input_map: np.ndarray) -> None:
        self.model = model
        self.lay = Layout(model.n, model.n_prescribed, 2 * len(model.forces))
        self.basis = _Basis(model, self.lay)
        self._tracked = tuple(self.LINEAR.index(n) for n in self.TRACKED)
        self.stepper = BlockStepper(model, self.output_matrix, input_map, self._tracked)
        self._ports = self.stepper.ext[:len(self.INPUTS)]
        self.out = np.zeros(len(self.OUTPUTS))
        self.t = 0.0
        self.events = 0

    @property
    def z(self) -> np.ndarray:
        """State [q, q̇] of the unit's bodies."""
        return self.stepper.z

    @property
    def tracked(self) -> tuple[int, ...]:
        """Indices into ``LINEAR`` of the outputs whose extremes over each step are outputs (``TRACKED``)."""
        return self._tracked

    def assessment(self) -> InStepAssessment:
        """What the unit computes within a step besides its linear outputs."""
        return InStepAssessment(self._tracked)

    def output_matrix(self, region: Region, v: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def initial_state(self, y: float = 0.0, psi: float = 0.0, vy: float = 0.0, vpsi: float = 0.0) -> None:
        """Set the initial displacement (m, rad) and rates (m/s, rad/s) of the unit's body."""
        if self.model.n:
            self.stepper.z[:] = (y, psi, vy, vpsi)
        self.stepper.region = self.stepper.region_now()

    def _set_ports(self, ports: Sequence[float]) -> None:
        self._ports[:] = ports

    def _compose(self, linear: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """All outputs (OUTPUTS order) from the linear ones and the tracked extremes over the step."""
        if not self._tracked:
            return linear
        ext = np.empty(2 * len(self._tracked))
        ext[0::2], ext[1::2] = hi, lo
        return np.concatenate([linear, ext])

    def _outputs_now(self, ports: Sequence[float]) -> np.ndarray:
        """Set the inputs ``ports`` (layout INPUTS) and return the linear outputs at the current state."""
        self._set_ports(ports)
        return self.stepper.outputs_now(1.0)

    def outputs_at(self, ports: Sequence[float]) -> np.ndarray:
        """The linear outputs (layout LINEAR) at the current state and time for the inputs ``ports``.

        What inputs set between two steps change at once (direct feedthrough); the state, the inputs
        the next step starts from and the contact region are left as they were.
        """
        st = self.stepper
        ext, region = st.ext.copy(), st.region
        try:
            return self._outputs_now(ports)
        finally:
            st.ext[:] = ext
            st.region = region

    def start(self, ports: Sequence[float]) -> np.ndarray:
        """Outputs at the initial time for the inputs ``ports`` (layout INPUTS).

        This default serves the units whose equations do not depend on the speed.
        """
        lin = self._outputs_now(ports)
        now = lin[list(self._tracked)]
        self.out = self._compose(lin, now, now)
        return self.out

    def step(self, ports: Sequence[float], h: float) -> np.ndarray:
        """Advance by h (s) with the inputs ``ports`` (layout INPUTS); return the outputs (speed-free units)."""
        self._ports[:] = ports
        lin, events = self.stepper.step(1.0, h)
        self.out = self._compose(lin, self.stepper.trk_min, self.stepper.trk_max)
        self.events += events
        self.t += h
        return self.out

    def speed(self) -> float:
        """The speed (m/s) the unit's equations are evaluated at (1: speed-free)."""
        return 1.0

    def prepare(self, h: float) -> None:
        """Compute the step matrix for steps of h (s) in the current region now, not in the first step."""
        self.stepper.step_matrix(self.stepper.region, self.speed(), h)

    def state_dict(self) -> dict:
        """Complete internal state as JSON-serialisable values."""
        return {"vec": self.stepper.vec.tolist(), "region": list(self.stepper.region),
                "out": self.out.tolist(), "t": self.t, "events": self.events, "v_last": self.stepper.v_last}

    def load_state(self, state: dict) -> None:
        """Restore a state from :meth:`state_dict`."""
        self.stepper.vec[:] = state["vec"]
        self.stepper.region = tuple(int(r) for r in state["region"])
        self.out = np.array(state["out"], dtype=float)
        self.t = float(state["t"])
        self.events = int(state["events"])
        self.stepper.v_last = state.get("v_last")


def _input_map(lay: Layout, n_ext: int, pairs: list[tuple[int, int]], numbers: Numbers) -> np.ndarray:
    """Selection matrix x_in[i] = ext[j] for (i, j) in pairs; the last entries (1) are joined."""
    P = numbers.zeros((lay.n_in, n_ext))
    for i, j in pairs:
        P[i, j] = 1.0
    P[-1, -1] = 1.0
    return P


def _selection(P: np.ndarray) -> list[int]:
    """For a selection matrix P (each row zero or one 1): per row the column of its 1, or -1."""
    picks = []
    for row in P:
        cols = np.flatnonzero(row)
        if len(cols) > 1 or (len(cols) == 1 and row[cols[0]] != 1.0):
            raise ValueError("the input map is not a selection")
        picks.append(int(cols[0]) if len(cols) else -1)
    return picks


#: np.dot without its ``__array_function__`` dispatch: the same C function, for ndarrays the same call
_dot = getattr(np.dot, "_implementation", np.dot)


@dataclass
class _ProfilePlan:
    """What :meth:`WheelsetUnit._step_profile` keeps while ``key`` = (region, v, v_lin, hs) stays the same:
    the residual function ``split`` (:meth:`WheelsetUnit._profile_residual_fn`), the output ``rows`` over
    [z; x_in] and whether they select the tracked y and y_r, the exponential maps per halving depth
    ((flow, G1 as a flat list), filled as the depths are met), the low-pass maps of a sub-step and the
    buffers of the flow product."""

    key: tuple
    split: Callable[[list[float]], tuple]
    rows: np.ndarray
    selecting: bool
    maps: list[tuple[np.ndarray, list[float]]]
    lowpass: tuple[np.ndarray, np.ndarray]
    vec: np.ndarray  # [z; x_in; r0], the flow product's argument
    prod: np.ndarray  # its result


class WheelsetUnit(_Unit):
    """One wheelset on track (docs/model.md §3) with its primary suspension to the frame.

    Inputs: running speed v (m/s), the frame's lateral displacement at the axle
    (m) and its yaw (rad) as Taylor triples, and the lateral force of a drive
    unit on the wheelset (N, with its rate). The track alignment at the axle,
    s = x + ∫v dt, is sampled internally and follows the cubic Hermite
    polynomial through its values and slopes at both ends of each step.
    """

    INPUTS = ["v", *kin("frame.y"), *kin("frame.psi"), *rate("F_drive")]
    LINEAR = [*kin("y"), *kin("psi"), "H", "F_creep", "M_creep", "F_gravity", "M_gravity",
              "F_flange", "y_track", "F_primary", "M_primary", "y_r"]
    TRACKED = ("H", "y", "y_r")
    OUTPUTS = [*LINEAR, "H_lp", "H_2m", *extrema(TRACKED), *extrema(["H_2m"])]
    DOCS = {
        "v": ("m/s", "running speed"),
        "frame.y": ("m", "lateral displacement of the frame at this axle"),
        "frame.psi": ("rad", "yaw angle of the frame"),
        "F_drive": ("N", "lateral force of the drive unit's hollow-shaft coupling on the wheelset"),
        "y": ("m", "lateral displacement of the wheelset"),
        "psi": ("rad", "yaw angle of the wheelset"),
        "H": ("N", "track shift force H = -(F_creep + F_gravity + F_flange), positive to +y"),
        "F_creep": ("N", "lateral creep force on the wheelset"),
        "M_creep": ("N.m", "creep yaw moment on the wheelset"),
        "F_gravity": ("N", "gravitational lateral force on the wheelset"),
        "M_gravity": ("N.m", "gravitational yaw moment on the wheelset"),
        "F_flange": ("N", "flange contact force on the wheelset"),
        "y_track": ("m", "track alignment at the axle"),
        "F_primary": ("N", "primary suspension lateral force on the frame at this axle"),
        "M_primary": ("N.m", "primary suspension yaw moment on the frame"),
        "y_r": ("m", "lateral displacement of the wheelset relative to the track, y - y_track"),
        "H_lp": ("N", "track shift force low-passed at 20 Hz (analog 4th-order Butterworth, EN 14363), "
                      "integrated on the sub-steps"),
        "H_2m": ("N", "mean of H_lp over the last 2 m run (EN 14363 sliding mean; over the distance run "
                      "while shorter)"),
    }

    #: Longest Runge–Kutta substep of the nonlinear path (creep saturation; the profile law with
    #: ``profile_integrator = "rk4"``), s.
    RK4_STEP = 0.5e-3
    #: Tolerances of the exponential integrator's embedded error estimate per sub-step (profile law):
    #: y (m), ψ (rad), ẏ (m/s), ψ̇ (rad/s).
    EXPONENTIAL_TOL = (5e-8, 5e-8, 2e-4, 2e-4)
    #: Most halvings deep of one sub-step by the exponential integrator's error control.
    EXPONENTIAL_HALVINGS = 6
    #: Relative spacing of the speeds the exponential integrator's linear part takes while the speed
    #: changes (the nearest node; the residual takes the difference to the speed itself).
    EXPONENTIAL_SPEED_GRID = 1e-2
    #: Sub-steps per shortest wavelength of the track input (fmus/README.md, "In-step extrema").
    SAMPLES_PER_WAVELENGTH = 8
    #: Longest sub-step, s: resolves the wheelset's own fastest motion (about 25 Hz).
    SAMPLE_STEP_MAX = 2.5e-3

    def __init__(self, p: BogieParams, x: float = 0.0, track: Track | None = None,
                 saturation: CreepSaturation | None = None, rk4_step: float | None = None,
                 samples_per_wavelength: int | None = None, sample_step_max: float | None = None,
                 numbers: Numbers = PLAIN, profile: ProfileContactLaw | None = None,
                 profile_integrator: str = "exponential") -> None:
        bodies, elements = wheelset_elements(p, "unit", x, "frame")
        if profile is not None:
            if saturation is not None:
                raise ValueError("saturation: the profile contact law has its own creep law (creep='polach')")
            if profile_integrator not in PROFILE_INTEGRATORS:
                raise ValueError(f"profile_integrator = {profile_integrator!r}: expected one of "
                                 f"{', '.join(PROFILE_INTEGRATORS)}")
            # the contact's linear law is the profile law's Jacobian at the centre (no flange spring): the
            # exact linear part of the exponential integrator; the rest of the law is the residual
            centred = profile.centred()
            elements = [replace(e, law=centred) if isinstance(e, Contact) else e for e in elements]
        model = Model(bodies, elements, prescribed=[Body("rail_unit", x, 1, 1), Body("frame", x, 1, 1)],
                      forces=[ForceInput("wheelset_unit", x, "drive")], numbers=numbers)
        self.law = model.contacts[0].law
        lay = Layout(model.n, model.n_prescribed, 2 * len(model.forces))
        n_ports = len(self.INPUTS)
        self._track_at = n_ports  # ext index of the 4 rail Taylor coefficients
        pairs = [(lay.u(d).start + 2, 1 + d) for d in range(3)]  # frame.y
        pairs += [(lay.u(d).start + 3, 4 + d) for d in range(3)]  # frame.psi
        pairs += [(lay.f(0).start, 7), (lay.f(1).start, 8)]  # F_drive
        pairs += [(lay.u(k).start, n_ports + k) for k in range(4)]  # rail.y
        super().__init__(model, _input_map(lay, n_ports + 5, pairs, numbers))
        self.p, self.x = p, x
        self.track = track or Track()
        self._irregular = not self.track.is_ideal
        self.s = x
        self._track_now = self.track.derivatives(self.s)
        self.saturation = saturation
        self.profile = profile
        self.profile_integrator = profile_integrator
        #: halvings of sub-steps done by the exponential integrator's error control so far
        self.halvings = 0
        self._nonlinear = saturation is not None or profile is not None
        self.rk4_step = self.RK4_STEP if rk4_step is None else _real(rk4_step)
        if not self.rk4_step > 0:
            raise ValueError(f"rk4_step = {rk4_step!r}: expected a substep > 0 s")
        self.samples_per_wavelength = (self.SAMPLES_PER_WAVELENGTH if samples_per_wavelength is None
                                       else int(samples_per_wavelength))
        if not self.samples_per_wavelength >= 1:
            raise ValueError(f"samples_per_wavelength = {samples_per_wavelength!r}: expected an integer >= 1")
        self.sample_step_max = self.SAMPLE_STEP_MAX if sample_step_max is None else float(sample_step_max)
        if not (self.sample_step_max > 0 and math.isfinite(self.sample_step_max)):
            raise ValueError(f"sample_step_max = {sample_step_max!r}: expected a sub-step > 0 s")
        self._lambda_min = self.track.shortest_wavelength
        self._lowpass = ExactLowPass()
        self._mean = DistanceWindowMean()
        self._h2m = 0.0
        self._sat_prev = np.zeros(len(self.TRACKED))
        self._macro: OrderedDict[tuple, MacroStep] = OrderedDict()
        self._exp_tol = tuple(float(t) for t in self.EXPONENTIAL_TOL)
        self._rail_at = (lay.u(0).start, lay.u(1).start)  # x_in indices of the rail's y and ẏ
        self._at = {name: k for k, name in enumerate(self.OUTPUTS)}
        self._input_picks = _selection(self.stepper.P)
        self._selecting: tuple = (None, False)  # (output rows, whether they select y and y_r)
        self._memo: tuple = ((), None, ())
        self._plan: _ProfilePlan | None = None  # the constants of the last _step_profile

    def assessment(self) -> InStepAssessment:
        """The tracked outputs, the sub-steps' port shift, the 20 Hz low-pass and its 2 m mean."""
        return InStepAssessment(self._tracked, True, self._port_shift_generator(), self._lowpass.augmented,
                                self._mean.window)

    def _port_shift_generator(self) -> np.ndarray:
        """D over the ports with :meth:`_shift_ports` (ports, τ) = ports + τ (D ports + τ/2 D² ports).

        Read off the shift itself (S(τ) = I + τD + τ²/2 D², so D = 2(S(1) - I) - (S(2) - I)/2) and checked
        on random ports, bit for bit in that Horner form.
        """
        n = len(self.INPUTS)
        saved = self._ports

        def shifted(ports: np.ndarray, tau: float) -> np.ndarray:
            self._ports = np.array(ports, dtype=float)  # a port it does not re-expand (v) stays as set
            self._shift_ports(list(ports), tau)
            return self._ports.copy()

        try:
            eye = np.eye(n)
            S1 = np.array([shifted(eye[i], 1.0) for i in range(n)]).T
            S2 = np.array([shifted(eye[i], 2.0) for i in range(n)]).T
            D = 2.0 * (S1 - eye) - 0.5 * (S2 - eye)
            rng = np.random.default_rng(1)
            for _ in range(4):
                x, tau = rng.normal(size=n), float(rng.uniform(1e-4, 1e-2))
                d1 = D @ x
                if not np.array_equal(shifted(x, tau), x + tau * (d1 + 0.5 * tau * (D @ d1))):
                    raise NotImplementedError(f"{type(self).__name__}._shift_ports is not a Taylor shift of its "
                                              "ports")
        finally:
            self._ports = saved
        return D

    def substeps(self, v: float, h: float) -> int:
        """Sub-steps of a step h (s) at speed v (m/s): m = ⌈h/Δ⌉, Δ = min(λ_min/(N_λ v), Δ_max)."""
        dt = min(self._lambda_min / (self.samples_per_wavelength * v), self.sample_step_max)
        return max(1, math.ceil(h / dt - 1e-9))

    def prepare(self, h: float) -> None:
        """Compute the step matrix for the sub-steps of a step h (s) in the current region now."""
        v = self.speed()
        self.stepper.step_matrix(self.stepper.region, v, h / self.substeps(v, h))

    # -- nonlinear path: optional creep saturation, or the profile contact law ------------------
    def _relative(self, z: np.ndarray, x: np.ndarray) -> tuple[float, float, float, float]:
        """(y_r, ẏ_r, ψ, ψ̇) at state z and inputs x_in (rail at index 0 of u)."""
        i, j = self._rail_at
        return float(z[0]) - float(x[i]), float(z[2]) - float(x[j]), float(z[1]), float(z[3])

    def _profile_components(self, rel: tuple[float, float, float, float], v: float) -> tuple[float, ...]:
        """The profile law's :meth:`~bogie_core.wheelrail.wheelset.ProfileContactLaw.components` at
        (y_r, ẏ_r, ψ, ψ̇) = ``rel`` and speed v (m/s); the last evaluation is reused for the same
        arguments (the first half of a halved sub-step starts where the sub-step started)."""
        memo = self._memo
        if rel != memo[0] or v != memo[1]:
            memo = self._memo = (rel, v, self.profile.fast_components(*rel, v))
        return memo[2]

    def _profile_split(self, rel: tuple[float, float, float, float], v: float,
                       v_linear: float) -> tuple[float, ...]:
        """(F_creep, M_creep, F_normal, M_normal) of the profile law at (y_r, ẏ_r, ψ, ψ̇) = ``rel`` and
        speed v (m/s), then (ΔF, ΔM): its force and moment less those of the unit's linear law (its
        Jacobian at the centre) taken at the speed ``v_linear`` of the linear equations (m/s)."""
        F_c, M_c, F_n, M_n = self._profile_components(rel, v)
        F, M = self.law.creep(*rel, v_linear)
        F_g, M_g = self.law.gravity(rel[0], rel[2])
        return F_c, M_c, F_n, M_n, F_c + F_n - (F + F_g), M_c + M_n - (M + M_g)

    def _profile_residual(self, z: Sequence[float], x: Sequence[float], v: float,
                          v_linear: float) -> tuple[float, float]:
        """(ΔF, ΔM) of :meth:`_profile_split` at state z and inputs x_in."""
        i, j = self._rail_at
        rel = (float(z[0]) - float(x[i]), float(z[2]) - float(x[j]), float(z[1]), float(z[3]))
        return self._profile_split(rel, v, v_linear)[4:]

    def _creep_correction(self, z: np.ndarray, x: np.ndarray, v: float) -> tuple[float, float]:
        """(ΔF, ΔM) on the wheelset beyond the linear law: the saturation's correction, or the profile
        law's beyond its Jacobian at the centre (:meth:`_profile_residual`)."""
        if self.profile is not None:
            return self._profile_residual(z, x, v, v)
        F, M = self.law.creep(*self._relative(z, x), v)
        return self.saturation.correction(F, M, self.law.l_0)

    def _saturate_outputs(self, out: np.ndarray, z: np.ndarray, x: np.ndarray, v: float,
                          v_linear: float | None = None) -> np.ndarray:
        """Add the nonlinear forces to the linear outputs (accelerations, H, creep and, with the profile
        law, gravitational force and moment; its flange forces are in the normal forces). ``v_linear``:
        the speed (m/s) the linear outputs were evaluated at (default v)."""
        out = out.copy()
        at = self._at.__getitem__  # an output's index
        if self.profile is not None:
            F_c, M_c, F_n, M_n, dF, dM = self._profile_split(self._relative(z, x), v,
                                                             v if v_linear is None else v_linear)
            # the linear outputs hold the Jacobian's forces: add the residual to the accelerations and
            # replace the forces by the law's (F_flange stays 0: the flange forces are in the normal forces)
            out[at("der(y,2)")] += dF / self.p.m_w
            out[at("der(psi,2)")] += dM / self.p.I_w
            out[at("H")] = -(F_c + F_n)
            out[at("F_creep")] = F_c
            out[at("M_creep")] = M_c
            out[at("F_gravity")] = F_n
            out[at("M_gravity")] = M_n
            return out
        dF, dM = self._creep_correction(z, x, v)
        out[at("der(y,2)")] += dF / self.p.m_w
        out[at("der(psi,2)")] += dM / self.p.I_w
        out[at("H")] -= dF
        out[at("F_creep")] += dF
        out[at("M_creep")] += dM
        return out

    def _advance(self, v: float, h: float) -> np.ndarray:
        """One exact (sub-)step of h (s) with the current inputs; the linear outputs at its end.

        Leaves the stepper's ``pieces`` and ``trk_min``/``trk_max`` for the step (with creep
        saturation or the profile law: one piece between the end values, with their secant as the rates).
        """
        if not self._nonlinear:
            lin, events = self.stepper.step(v, h)
            self.events += events
            return lin

        def extra(z: np.ndarray, x: np.ndarray) -> np.ndarray:
            return np.array(self._creep_correction(z, x, v))

        idx = list(self._tracked)
        before = self._sat_prev
        st = self.stepper
        v_lin = v
        if self.profile is not None and self.profile_integrator == "exponential":
            # while the speed changes, the linear part at the nearest node of the speed grid (its matrix
            # exponentials cached per node), the residual at the speed itself: the same equations
            if st.v_last is not None and st.v_last != v:
                v_lin = grid_speed(v, self.EXPONENTIAL_SPEED_GRID)
            out, x_end, halvings = st.step_exponential(v_lin, h, lambda z, x: self._profile_residual(z, x, v, v_lin),
                                                       self._exp_tol, self.EXPONENTIAL_HALVINGS)
            st.v_last = v
            self.halvings += halvings
        else:
            substeps = max(1, math.ceil(h / self.rk4_step - 1e-9))
            out, x_end = st.step_nonlinear(v, h, extra, substeps)
        lin = self._saturate_outputs(out, st.z, x_end, v, v_lin)
        after = self._sat_prev = lin[idx]
        slope = (after - before) / h
        st.pieces = [(h, np.concatenate([before, slope]), np.concatenate([after, slope]))]
        np.minimum(before, after, out=st.trk_min)
        np.maximum(before, after, out=st.trk_max)
        return lin

    def _compose(self, linear: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 h2m_lo: float | None = None, h2m_hi: float | None = None) -> np.ndarray:
        out = _Unit._compose(self, np.concatenate([linear, (self._lowpass.value, self._h2m)]), lo, hi)
        return np.concatenate([out, (self._h2m if h2m_hi is None else h2m_hi,
                                     self._h2m if h2m_lo is None else h2m_lo)])

    def output_matrix(self, region: Region, v: float) -> np.ndarray:
        b, law = self.basis, self.law
        y_r = b.e("q", 0) - b.e("u", 0)
        yd_r = b.e("qd", 0) - b.e("ud", 0)
        psi, psid = b.e("q", 1), b.e("qd", 1)
        # inlines ContactLaw.creep, .gravity, .flange and .track_shift_force (contact.py) as output rows
        # (tests/core/test_inlined_laws.py checks them against the law)
        F_c = -2 * law.f_eta / v * yd_r + 2 * law.f_eta * psi
        M_c = -2 * law.f_xi * law.l_0 * (law.lambda_e / law.r_0 * y_r + law.l_0 / v * psid)
        F_g, M_g = -law.k_gy * y_r, -law.k_gpsi * psi
        side = region[0]
        F_fl = (-law.k_r * y_r + side * law.k_r * law.delta * b.e("one") - law.c_r * yd_r
                if side else self.model.numbers.zeros_like(y_r))
        F_p, _ = b.reaction("frame", v)
        return np.vstack([b.e("q", 0), b.e("qd", 0), b.e("qdd", 0), psi, psid, b.e("qdd", 1),
                          -(F_c + F_g + F_fl), F_c, M_c, F_g, M_g, F_fl, b.e("u", 0), F_p[0], F_p[1], y_r])

    def _set_track(self, coefficients: tuple[float, float, float, float]) -> None:
        self.stepper.ext[self._track_at:self._track_at + 4] = coefficients

    def _set_rail(self, start: tuple[float, float, float], end: tuple[float, float, float], v: float,
                  hs: float) -> None:
        """Rail inputs of a sub-step of hs (s): :meth:`_rail_coefficients`."""
        self._set_track(self._rail_coefficients(start, end, v, hs))

    @staticmethod
    def _rail_coefficients(start: tuple[float, float, float], end: tuple[float, float, float], v: float,
                           hs: float) -> tuple[float, float, float, float]:
        """Rail inputs of a sub-step of hs (s): the cubic Hermite through the track's (y_t, dy_t/ds) at its
        ends (``track.derivatives``) run at v (m/s), as Taylor coefficients (MacroStep composes the same)."""
        y0, d0, _ = start
        y1, d1, _ = end
        yd0, yd1 = v * d0, v * d1
        return (y0, yd0, 2 * (3 * (y1 - y0) / hs - 2 * yd0 - yd1) / hs,
                6 * (2 * (y0 - y1) / hs + yd0 + yd1) / (hs * hs))

    def speed(self) -> float:
        """The running speed input v (m/s)."""
        return float(self._ports[0])

    def _track_exact(self, v: float) -> None:
        """Rail inputs that reproduce the exact track, slope and curvature at the current s."""
        y, d, dd = self._track_now
        self._set_track((y, v * d, v * v * dd, 0.0))

    def _outputs_now(self, ports: Sequence[float]) -> np.ndarray:
        """Set the inputs ``ports`` and the exact track at the current s; the linear outputs at the current state."""
        v = check_speed(float(ports[0]))
        self._set_ports(ports)
        self._track_exact(v)
        lin = self.stepper.outputs_now(v)
        if self._nonlinear:
            lin = self._saturate_outputs(lin, self.stepper.z, self.stepper.x_in(), v)
        return lin

    def start(self, ports: Sequence[float]) -> np.ndarray:
        """Outputs at the initial time for the inputs ``ports`` (layout INPUTS)."""
        lin = self._outputs_now(ports)
        H0 = float(lin[self._tracked[0]])
        self._lowpass.reset(H0)
        self._mean = DistanceWindowMean()
        self._h2m = H0
        now = self._sat_prev = lin[list(self._tracked)]
        self.out = self._compose(lin, now, now)
        return self.out

    def _shift_ports(self, ports: Sequence[float], tau: float) -> None:
        """The ports re-expanded about τ (s) into the step: frame.y, frame.psi triples, F_drive pair."""
        self._ports[1:9] = self._shifted_ports(ports, tau)

    @staticmethod
    def _shifted_ports(ports: Sequence[float], tau: float) -> list[float]:
        """Ports 1..8 (frame.y, frame.psi triples, F_drive pair) re-expanded about τ (s) into the step."""
        y, d, dd, p, pd, pdd, f, fd = ports[1:9]
        return [y + tau * (d + 0.5 * tau * dd), d + tau * dd, dd,
                p + tau * (pd + 0.5 * tau * pdd), pd + tau * pdd, pdd, f + tau * fd, fd]

    def step(self, ports: Sequence[float], h: float) -> np.ndarray:
        """Advance by h (s) with the inputs ``ports`` (layout INPUTS); return the outputs.

        The step is done as :meth:`substeps` equal sub-steps, each with the track as the cubic
        Hermite through its exact values and slopes at the sub-step ends, and the ports
        re-expanded about the sub-step start (fmus/README.md, "In-step extrema"). With linear
        creep at a constant speed, the sub-steps are first taken as one composed product
        (:mod:`bogie_core.macro_step`); if any sub-step may leave the contact region (a flange
        event to locate) or a value is not finite, the step is done by :meth:`step_substeps`,
        the sub-step loop itself, which is also the reference the composed path is tested against.
        With the profile law's exponential integrator the step is :meth:`_step_profile`, the same
        sub-step loop on Python floats (tested bit for bit against :meth:`step_substeps`).
        """
        v = ports[0]
        if not v >= V_MIN:
            check_speed(float(v))
        m = self.substeps(v, h)
        st = self.stepper
        if not self._nonlinear and (st.v_last is None or st.v_last == v):
            out = self._step_composed(list(ports), v, h, m)
            if out is not None:
                return out
        if self.profile is not None and self.profile_integrator == "exponential":
            return self._step_profile(ports, v, h, m)
        return self._step_loop(ports, v, h, m)

    def step_substeps(self, ports: Sequence[float], h: float) -> np.ndarray:
        """:meth:`step` done sub-step by sub-step (the reference of the composed path)."""
        v = ports[0]
        if not v >= V_MIN:
            check_speed(float(v))
        return self._step_loop(ports, v, h, self.substeps(v, h))

    def _macro_step(self, v: float, h: float, m: int) -> MacroStep:
        """The cached composed map of the m sub-steps of h (s) in the current region at speed v (m/s)."""
        key = (self.stepper.region, v, h, m)
        ms = self._macro.get(key)
        if ms is not None:
            self._macro.move_to_end(key)
            return ms
        hs = h / m
        phi, gam = self._lowpass.maps(hs)
        ms = MacroStep(self.stepper.step_matrix(self.stepper.region, v, hs), len(self.INPUTS), self._track_at,
                       self._irregular, v, hs, m, phi, gam)
        self._macro[key] = ms
        if len(self._macro) > MACRO_CACHE_SIZE:
            self._macro.popitem(last=False)
        return ms

    def _step_composed(self, ports: list[float], v: float, h: float, m: int) -> np.ndarray | None:
        """:meth:`step` as one product of the composed map; None (nothing changed) if the loop must do it."""
        st = self.stepper
        region = st.region
        ms = self._macro_step(v, h, m)
        hs = ms.hs
        X = ms.X
        self._ports[:] = ports
        X[:ms.nodes_at] = st.vec
        s, ds = self.s, v * hs
        nodes = None
        if self._irregular:
            nodes = [self._track_now]
            for _ in range(m):
                s += ds
                nodes.append(self.track.derivatives(s))
            a = ms.nodes_at
            X[a:a + m + 1] = [n[0] for n in nodes]
            X[a + m + 1:a + 2 * m + 2] = [n[1] for n in nodes]
        else:
            for _ in range(m):
                s += ds
        X[ms.lowpass_at:] = self._lowpass.x
        np.dot(ms.M, X, out=ms.res)
        r = ms.res.tolist()
        if not math.isfinite(sum(r)):
            return None
        per, n_chk, k = ms.per_sub, ms.n_chk, ms.n_trk
        # the stepper's region test of each sub-step (BlockStepper.step): all must stay in the region
        for j in range(m):
            if not st.stays(region, r[j * per:j * per + n_chk], hs):
                return None
        lo, hi = [math.inf] * k, [-math.inf] * k
        h2_lo, h2_hi = math.inf, -math.inf
        mean, I0, h2m = self._mean, self._lowpass.integral, self._h2m
        k2, k4 = 2 * k, 4 * k
        for j in range(m):
            b = j * per + n_chk
            substep_extrema(lo, hi, r[b:b + k4], hs)
            I1 = r[b + k4 + 4]
            mean.push(ds, v * (I1 - I0))
            I0 = I1
            h2m = mean.mean(r[b + k4])
            if mean.full:
                h2_lo, h2_hi = min(h2_lo, h2m), max(h2_hi, h2m)
        # leave everything as the loop leaves it: state, last sub-step's ports, rail coefficients and pieces
        b = (m - 1) * per + n_chk
        lowpass = r[b + k4:b + k4 + 5]
        self._lowpass.x = np.array(lowpass)
        end = m * per
        st.z[:] = r[end:end + ms.n_z]
        st.v_last = v
        st.pieces = [(hs, np.array(r[b:b + k2]), np.array(r[b + k2:b + k4]))]
        if m > 1:
            self._shift_ports(ports, (m - 1) * hs)
        if nodes is not None:
            self._set_rail(nodes[-2], nodes[-1], v, hs)
            self._track_now = nodes[-1]
        self.s = s
        self._h2m = h2m
        self.t += h
        if h2_lo > h2_hi:
            h2_lo = h2_hi = h2m
        out = r[end + ms.n_z:]  # the OUTPUTS layout of _compose: linear, H_lp, H_2m, extrema, H_2m extrema
        out += (lowpass[0], h2m)
        for i in range(k):
            out += (hi[i], lo[i])
        out += (h2_hi, h2_lo)
        self.out = np.array(out)
        return self.out

    def _step_loop(self, ports: Sequence[float], v: float, h: float, m: int) -> np.ndarray:
        """The sub-step loop of :meth:`step`."""
        hs = h / m
        ports = list(ports)
        self._ports[:] = ports
        st, k = self.stepper, len(self._tracked)
        lo, hi = np.full(k, math.inf), np.full(k, -math.inf)
        h2_lo, h2_hi = math.inf, -math.inf
        I0 = self._lowpass.integral
        v_prev = st.v_last
        for j in range(m):
            if j:
                self._shift_ports(ports, j * hs)
                st.v_last = v_prev  # every sub-step takes the path of a speed change since the last step
            track_next = None
            if self._irregular:
                track_next = self.track.derivatives(self.s + v * hs)
                self._set_rail(self._track_now, track_next, v, hs)
            lin = self._advance(v, hs)
            self.s += v * hs
            if track_next is not None:
                self._track_now = track_next
            np.minimum(lo, st.trk_min, out=lo)
            np.maximum(hi, st.trk_max, out=hi)
            for tau, a, b in st.pieces:
                self._lowpass.advance(tau, a[0], a[k], b[0], b[k])
            I1 = self._lowpass.integral
            self._mean.push(v * hs, v * (I1 - I0))
            I0 = I1
            self._h2m = self._mean.mean(self._lowpass.value)
            if self._mean.full:
                h2_lo, h2_hi = min(h2_lo, self._h2m), max(h2_hi, self._h2m)
        self.t += h
        if h2_lo > h2_hi:
            h2_lo = h2_hi = self._h2m
        self.out = self._compose(lin, lo, hi, h2_lo, h2_hi)
        return self.out

    def _profile_residual_fn(self, v: float, v_linear: float) -> Callable[[list[float]], tuple]:
        """r([z; x_in]) → (F_c, M_c, F_n, M_n, ΔF, ΔM) of :meth:`_profile_split` at speed v (m/s), the linear
        law at ``v_linear`` (m/s), on Python floats. Inlines ContactLaw.creep and ContactLaw.gravity of the
        unit's centred law (contact.py) in the same order of operations: the results are bit for bit those
        of :meth:`_profile_split` (tests/core/test_unit_profile.py compares :meth:`_step_profile`, which
        uses it, with :meth:`step_substeps`, which uses :meth:`_profile_split`)."""
        c = self.law
        i, j = self._rail_at
        n2 = 2 * self.model.n
        fast = self.profile.fast_components
        c_f = -2.0 * c.f_eta  # -2.0 * f_eta * (...) is evaluated as (-2.0 * f_eta) * (...)
        c_m = -2.0 * c.f_xi * c.l_0
        lam, r_0, l_0, k_gy, k_gpsi = c.lambda_e, c.r_0, c.l_0, -c.k_gy, -c.k_gpsi

        i, j = i + n2, j + n2

        def split(w: list[float]) -> tuple[float, ...]:
            y_r, yd_r, psi, psid = w[0] - w[i], w[2] - w[j], w[1], w[3]
            F_c, M_c, F_n, M_n = fast(y_r, yd_r, psi, psid, v)
            F = c_f * (yd_r / v_linear - psi)
            M = c_m * (lam * y_r / r_0 + l_0 * psid / v_linear)
            return F_c, M_c, F_n, M_n, F_c + F_n - (F + k_gy * y_r), M_c + M_n - (M + k_gpsi * psi)

        return split

    def _selecting_rows(self, rows: np.ndarray) -> bool:
        """True if the tracked outputs (H, y, y_r) have the output rows over [z; x_in] that select y = z[0]
        and y_r = z[0] - rail y, ones and zeros (any order of the product's sum gives one rounding)."""
        last = self._selecting
        if last[0] is not rows:
            n2, n_cols = 2 * self.model.n, rows.shape[1]
            y, y_r = np.zeros(n_cols), np.zeros(n_cols)
            y[0] = y_r[0] = 1.0
            y_r[n2 + self._rail_at[0]] = -1.0
            ok = self.TRACKED == ("H", "y", "y_r") and np.array_equal(rows[self._at["y"]], y) and \
                np.array_equal(rows[self._at["y_r"]], y_r)
            last = self._selecting = (rows, ok)
        return last[1]

    def _profile_plan(self, v: float, v_lin: float, hs: float) -> _ProfilePlan:
        """The constants of :meth:`_step_profile` for sub-steps of hs (s) at speed v, the linear part at
        ``v_lin`` (m/s), in the current region: computed once and kept while they stay the same."""
        st = self.stepper
        key = (st.region, v, v_lin, hs)
        plan = self._plan
        if plan is not None and plan.key == key:
            return plan
        rows = st._output_rows(st.region, v_lin)
        n_w = 2 * st.n + st.P.shape[0]
        plan = self._plan = _ProfilePlan(key, self._profile_residual_fn(v, v_lin), rows, self._selecting_rows(rows), [],
                                         self._lowpass.maps(hs), np.empty(n_w + st.n), np.empty(n_w))
        return plan

    def _depth_maps(self, plan: _ProfilePlan, depth: int) -> tuple[np.ndarray, list[float]]:
        """(flow, G1 as 8 floats row by row) of the exponential maps of a sub-step halved ``depth`` times
        (τ = hs / 2^depth, as the halvings compute it: τ/2 at each level)."""
        maps = plan.maps
        region, _, v_lin, tau = plan.key
        for _ in range(len(maps)):
            tau = 0.5 * tau
        while len(maps) <= depth:
            em = self.stepper.exponential_maps(region, v_lin, tau)
            maps.append((em.flow, [g for row in em.g1 for g in row]))
            tau = 0.5 * tau
        return maps[depth]

    def _step_profile(self, ports: Sequence[float], v: float, h: float, m: int) -> np.ndarray:
        """:meth:`_step_loop` with the profile law's exponential integrator (:meth:`_advance`,
        :meth:`_saturate_outputs`, the low-pass, the 2 m mean) on Python floats: the same operations on
        the same values in the same order, so the same bits, with the numpy products where the
        reference has them (the exponential maps, the output rows, the low-pass maps); fewer
        conversions, copies and calls. It inlines :meth:`BlockStepper.exponential_advance` (its
        recursion of halvings as a loop over a stack of the halves still to do, its error measure
        :func:`~bogie_core.partition.exponential_error` written out) and
        :meth:`~bogie_core.assessment.ExactLowPass.advance` (tests/core/test_unit_profile.py compares
        this loop with :meth:`step_substeps`, which calls them). The unit is left as the loop leaves it
        (a step that raises StepError leaves the state of the last completed sub-step undefined)."""
        hs = h / m
        ports = list(ports)
        st = self.stepper
        v_lin = v
        if st.v_last is not None and st.v_last != v:
            v_lin = grid_speed(v, self.EXPONENTIAL_SPEED_GRID)
        plan = self._profile_plan(v, v_lin, hs)
        split, rows, selecting, maps_at = plan.split, plan.rows, plan.selecting, plan.maps
        lp_phi, lp_gam = plan.lowpass
        vec, prod, dot = plan.vec, plan.prod, _dot
        n_w = len(vec) - st.n  # [z; x_in], then the residual
        depth_maps = self._depth_maps
        rail = 2 * st.n + self._rail_at[0]  # index of the rail's y in [z; x_in]
        at = self._at
        a_ydd, a_psidd, a_H = at["der(y,2)"], at["der(psi,2)"], at["H"]
        a_fc, a_mc, a_fg, a_mg = at["F_creep"], at["M_creep"], at["F_gravity"], at["M_gravity"]
        m_w, I_w = self.p.m_w, self.p.I_w
        idx, k = self._tracked, len(self._tracked)
        t0, t1, t2, t3 = self._exp_tol
        max_depth = self.EXPONENTIAL_HALVINGS
        lowpass, mean = self._lowpass, self._mean
        lx = lowpass.x
        n2 = 2 * st.n
        before = self._sat_prev.tolist()
        lo, hi = [math.inf] * k, [-math.inf] * k
        h2_lo, h2_hi = math.inf, -math.inf
        I1 = I0 = lowpass.integral
        h2m, lp_value = self._h2m, lowpass.value
        z = st.z.tolist()
        ds = v * hs
        hs2 = hs * hs
        halvings = 0
        # ext = [ports, rail coefficients, 1] on Python floats; x_in = P ext picked from it (P selects: the
        # product's value, a -0.0 made +0.0 as the product's sum makes it)
        picks = self._input_picks
        e = [float(q) for q in ports] + st.ext[self._track_at:].tolist()
        r = self._track_at
        shifted, coefficients = self._shifted_ports, self._rail_coefficients
        track_at = self.track.derivatives if self._irregular else None
        s, track_now = self.s, self._track_now
        for jj in range(m):
            if jj:
                e[1:9] = shifted(ports, jj * hs)
            if track_at is not None:
                track_next = track_at(s + ds)
                e[r:r + 4] = coefficients(track_now, track_next, v, hs)
                track_now = track_next
            # BlockStepper.exponential_advance from w = [z; x_in]: the sub-step, or its halves in turn
            w = z + [e[c] + 0.0 if c >= 0 else 0.0 for c in picks]
            _, _, _, _, f0, m0 = split(w)  # r0 = (ΔF, ΔM) at the start
            vec[:n_w] = w  # [w; r0] (a halved step's first half starts from the same)
            vec[n_w], vec[n_w + 1] = f0, m0
            depth, halves = 0, []  # the depths of the second halves still to do, the innermost last
            while True:
                flow, g = maps_at[depth] if depth < len(maps_at) else depth_maps(plan, depth)
                # np.dot: the BLAS product of @ without the ufunc's overhead (_dot)
                end = dot(flow, vec, out=prod).tolist()  # [Φ z0 + GL x0 + G0 r0; S x0]
                _, _, _, _, f1, m1 = split(end)  # r1 at the predictor
                d0, d1 = f1 - f0, m1 - m0
                e0, e1 = 0.0 + g[0] * d0 + g[1] * d1, 0.0 + g[2] * d0 + g[3] * d1
                e2, e3 = 0.0 + g[4] * d0 + g[5] * d1, 0.0 + g[6] * d0 + g[7] * d1
                if depth < max_depth:
                    err = abs(e0) / t0  # exponential_error: max(|δ_i| / tol_i) as max() picks it
                    q = abs(e1) / t1
                    if q > err:
                        err = q
                    q = abs(e2) / t2
                    if q > err:
                        err = q
                    q = abs(e3) / t3
                    if q > err:
                        err = q
                    if err > 1.0:  # the first half from the same start (and r0), then the second
                        halvings += 1
                        depth += 1
                        halves.append(depth)
                        continue
                end[0], end[1], end[2], end[3] = end[0] + e0, end[1] + e1, end[2] + e2, end[3] + e3
                if not halves:
                    break
                depth = halves.pop()
                _, _, _, _, f0, m0 = split(end)
                vec[:n_w] = end
                vec[n_w], vec[n_w + 1] = f0, m0
            if not all(map(math.isfinite, end[:n2])):
                raise StepError("non-finite state")
            z = end[:n2]
            F_c, M_c, F_n, M_n, dF, dM = split(end)
            if jj < m - 1 and selecting:
                # the tracked outputs of a sub-step before the last: H (the law's), y and y_r, whose output
                # rows select z[0] and z[0] - rail (the product's value: one rounding, -0.0 made +0.0)
                after = [-(F_c + F_n), end[0] + 0.0, end[0] - end[rail]]
            else:
                lin = dot(rows, end).tolist()
                lin[a_ydd] += dF / m_w
                lin[a_psidd] += dM / I_w
                lin[a_H] = -(F_c + F_n)
                lin[a_fc], lin[a_mc], lin[a_fg], lin[a_mg] = F_c, M_c, F_n, M_n
                after = [lin[t] for t in idx]
            s += ds
            for t in range(k):  # lo = min(lo, min(a, b)), hi = max(hi, max(a, b)) as min() and max() pick
                a, b = before[t], after[t]
                c = b if b < a else a
                if c < lo[t]:
                    lo[t] = c
                c = b if b > a else a
                if c > hi[t]:
                    hi[t] = c
            if hs > 0.0:  # ExactLowPass.advance of the piece: the cubic through (H, its secant) at both ends
                x0, x1 = before[0], after[0]
                d0 = (x1 - x0) / hs
                lx = dot(lp_phi, lx) + dot(lp_gam, (x0, d0, 2.0 * (3.0 * (x1 - x0) / hs - 2.0 * d0 - d0) / hs,
                                                    6.0 * (2.0 * (x0 - x1) / hs + d0 + d0) / hs2))
                lxl = lx.tolist()
                lp_value, I1 = lxl[0], lxl[4]
            mean.push(ds, v * (I1 - I0))
            I0 = I1
            h2m = mean.mean(lp_value)
            if mean.full:
                h2_lo, h2_hi = min(h2_lo, h2m), max(h2_hi, h2m)
            if jj < m - 1:
                before = after
        lowpass.x = lx
        self._h2m = h2m
        self.s, self._track_now = s, track_now
        st.z[:] = z
        st.ext[:] = e
        st.v_last = v
        self.halvings += halvings
        self._sat_prev = np.array(after)
        slope = [(b - a) / hs for a, b in zip(before, after)]
        st.pieces = [(hs, np.array(before + slope), np.array(after + slope))]
        st.trk_min[:] = [min(a, b) for a, b in zip(before, after)]
        st.trk_max[:] = [max(a, b) for a, b in zip(before, after)]
        self.t += h
        if h2_lo > h2_hi:
            h2_lo = h2_hi = h2m
        out = [*lin, lp_value, h2m]
        for t in range(k):
            out += (hi[t], lo[t])
        out += (h2_hi, h2_lo)
        self.out = np.array(out)
        return self.out

    def state_dict(self) -> dict:
        return {**super().state_dict(), "s": self.s, "lowpass": self._lowpass.x.tolist(),
                "mean": self._mean.state(), "h2m": self._h2m}

    def load_state(self, state: dict) -> None:
        super().load_state(state)
        self.s = float(state["s"])
        self._track_now = self.track.derivatives(self.s)
        self._sat_prev = self.out[list(self._tracked)]
        if "lowpass" in state:
            self._lowpass.x = np.array(state["lowpass"], dtype=float)
            self._mean.load(state["mean"])
            self._h2m = float(state["h2m"])


#: Axle slots of the frame unit (2 or 3 of them are used).
MAX_AXLES = 3


class FrameUnit(_Unit):
    """The bogie frame with primary and secondary suspension (docs/model.md §4).

    Inputs per axle slot k = 1..3: the wheelset's lateral displacement (m) and
    yaw (rad) as Taylor triples, and the drive unit's lateral force (N, at the
    axle) and yaw moment (N m) on the frame with their rates; then the car
    body's lateral displacement at the bogie centre and its yaw (zero for a
    fixed car body). Only the first ``len(x_axles)`` slots are used.
    """

    INPUTS = [
        *[n for k in range(1, MAX_AXLES + 1) for n in (*kin(f"wheelset{k}.y"), *kin(f"wheelset{k}.psi"))],
        *[n for k in range(1, MAX_AXLES + 1) for n in (*rate(f"drive{k}.F"), *rate(f"drive{k}.M"))],
        *kin("carbody.y"), *kin("carbody.psi"),
    ]
    LINEAR = [*kin("y"), *kin("psi"), *[n for k in range(1, MAX_AXLES + 1) for n in kin(f"axle{k}.y")],
              *rate("carbody.F"), *rate("carbody.M")]
    TRACKED = ("y", "psi")
    OUTPUTS = [*LINEAR, *extrema(TRACKED)]
    DOCS = {
        **{f"wheelset{k}.y": ("m", f"lateral displacement of wheelset {k}") for k in range(1, MAX_AXLES + 1)},
        **{f"wheelset{k}.psi": ("rad", f"yaw angle of wheelset {k}") for k in range(1, MAX_AXLES + 1)},
        **{f"drive{k}.F": ("N", f"lateral force of drive unit {k} on the frame at axle {k}")
           for k in range(1, MAX_AXLES + 1)},
        **{f"drive{k}.M": ("N.m", f"yaw moment of drive unit {k} on the frame about axle {k}")
           for k in range(1, MAX_AXLES + 1)},
        **{f"axle{k}.y": ("m", f"lateral displacement of the frame at axle {k}") for k in range(1, MAX_AXLES + 1)},
        "carbody.y": ("m", "lateral displacement of the car body at the bogie centre"),
        "carbody.psi": ("rad", "yaw angle of the car body"),
        "carbody.F": ("N", "secondary suspension lateral force on the car body at the bogie centre"),
        "carbody.M": ("N.m", "secondary suspension yaw moment on the car body"),
        "y": ("m", "lateral displacement of the frame centre"),
        "psi": ("rad", "yaw angle of the frame"),
    }

    def __init__(self, p: BogieParams, x_axles: Sequence[float] | None = None,
                 m_f: float | None = None, I_f: float | None = None, x_cm: float = 0.0,
                 numbers: Numbers = PLAIN) -> None:
        x_axles = tuple(x_axles) if x_axles is not None else (p.b, -p.b)
        if not 1 <= len(x_axles) <= MAX_AXLES:
            raise ValueError(f"x_axles = {x_axles}: expected 1 to {MAX_AXLES} axle positions")
        self.x_axles = x_axles
        # The body sits at its centre of mass x_cm (m ahead of the bogie centre; m_f, I_f about it):
        # non-zero when drives are lumped into the frame (bogie.rigid_frame). Outputs refer to the bogie centre.
        self.x_cm = _real(x_cm)
        frame = Body("frame", self.x_cm, p.m_f if m_f is None else m_f, p.I_f if I_f is None else I_f)
        wheelsets = [Body(f"wheelset{k}", x, 1, 1) for k, x in enumerate(x_axles, start=1)]
        elements = [e for k, x in enumerate(x_axles, start=1)
                    for e in primary_elements(p, f"wheelset{k}", x, "frame")]
        elements += secondary_elements(p, "frame", "carbody")
        model = Model([frame], elements, prescribed=[*wheelsets, Body("carbody", 0.0, 1, 1)],
                      forces=[ForceInput("frame", x, f"drive{k}") for k, x in enumerate(x_axles, start=1)],
                      numbers=numbers)
        lay, na = Layout(model.n, model.n_prescribed, 2 * len(model.forces)), len(x_axles)
        pairs = []
        for k in range(na):
            pairs += [(lay.u(d).start + 2 * k + c, 6 * k + 3 * c + d) for c in range(2) for d in range(3)]
            pairs += [(lay.f(d).start + 2 * k + c, 6 * MAX_AXLES + 4 * k + 2 * c + d)
                      for c in range(2) for d in range(2)]
        pairs += [(lay.u(d).start + 2 * na + c, 10 * MAX_AXLES + 3 * c + d) for c in range(2) for d in range(3)]
        super().__init__(model, _input_map(lay, len(self.INPUTS) + 1, pairs, numbers))

    def output_matrix(self, region: Region, v: float) -> np.ndarray:
        b, x_cm = self.basis, self.x_cm
        rows = [b.point(0, -x_cm, d) for d in range(3)] + [b.e(p, 1) for p in ("q", "qd", "qdd")]
        for k in range(MAX_AXLES):
            x = self.x_axles[k] if k < len(self.x_axles) else 0.0
            rows += [b.point(0, x - x_cm, d) for d in range(3)]
        f, df = b.reaction("carbody", v)
        return np.vstack([*rows, f[0], df[0], f[1], df[1]])

    def initial_state(self, y: float = 0.0, psi: float = 0.0, vy: float = 0.0, vpsi: float = 0.0) -> None:
        """Initial lateral displacement (m) at the bogie centre, yaw (rad) and their rates."""
        super().initial_state(y + self.x_cm * psi, psi, vy + self.x_cm * vpsi, vpsi)


class DriveUnitModel(_Unit):
    """A drive unit suspended from the frame at axle x (docs/model.md §5).

    Inputs: the frame's lateral displacement at the axle (m) and its yaw (rad),
    and the wheelset's lateral displacement (m), as Taylor triples (the
    wheelset matters only for the hollow-shaft coupling of the physical
    parameterisation). Outputs: the motion of the drive's centre of mass, the
    force (N, at the axle) and moment (N m) it puts on the frame, the coupling
    force on the wheelset (N), each with its rate, and the drive's lateral
    displacement relative to the frame at its centre of mass (m).
    """

    INPUTS = [*kin("frame.y"), *kin("frame.psi"), *kin("wheelset.y")]
    LINEAR = [*kin("y"), *kin("psi"), *rate("F_frame"), *rate("M_frame"), *rate("F_wheelset"), "y_rel"]
    TRACKED = ("y_rel",)
    OUTPUTS = [*LINEAR, *extrema(TRACKED)]
    DOCS = {
        "frame.y": ("m", "lateral displacement of the frame at the drive's axle"),
        "frame.psi": ("rad", "yaw angle of the frame"),
        "wheelset.y": ("m", "lateral displacement of the drive's wheelset"),
        "y": ("m", "lateral displacement of the drive's centre of mass"),
        "psi": ("rad", "yaw angle of the drive"),
        "F_frame": ("N", "lateral force of the drive on the frame at the axle"),
        "M_frame": ("N.m", "yaw moment of the drive on the frame about the axle"),
        "F_wheelset": ("N", "lateral force of the hollow-shaft coupling on the wheelset"),
        "y_rel": ("m", "lateral displacement of the drive relative to the frame at its centre of mass"),
    }

    def __init__(self, drive: Drive, x: float = 0.0, numbers: Numbers = PLAIN) -> None:
        bodies, elements = drive_elements(drive, "unit", x, frame="frame")
        model = Model(bodies, elements, prescribed=[Body("frame", x, 1, 1), Body("wheelset_unit", x, 1, 1)],
                      numbers=numbers)
        self.drive, self.x = drive, x
        self.x_g = bodies[0].x if bodies else x
        lay = Layout(model.n, model.n_prescribed, 0)
        pairs = [(lay.u(d).start + c, 3 * c + d) for c in range(3) for d in range(3)]
        super().__init__(model, _input_map(lay, len(self.INPUTS) + 1, pairs, numbers))

    @property
    def rigid(self) -> bool:
        """True if the drive is fixed to the frame (physical h = 0): no body of its own."""
        return self.model.n == 0

    def output_matrix(self, region: Region, v: float) -> np.ndarray:
        b, dx = self.basis, self.x_g - self.x
        parts = ("u", "ud", "udd")
        frame_at_g = [b.e(parts[d], 0) + dx * b.e(parts[d], 1) for d in range(3)]
        if self.rigid:
            motion = frame_at_g + [b.e(p, 1) for p in parts]
            y_rel = self.model.numbers.zeros(self.lay.n_basis)
        else:
            motion = [b.point(0, 0.0, d) for d in range(3)] + [b.e(p, 1) for p in ("q", "qd", "qdd")]
            y_rel = motion[0] - frame_at_g[0]
        f, df = b.reaction("frame", v)
        fw, dfw = b.reaction("wheelset_unit", v)
        return np.vstack([*motion, f[0], df[0], f[1], df[1], fw[0], dfw[0], y_rel])


class CarBodyUnit(_Unit):
    """A rigid car body in lateral and yaw carried on two bogies (docs/model.md §1, §4 with the car body moving).

    Inputs per bogie k = 1, 2: the secondary suspension's lateral force (N) on
    the car body at the bogie pivot and its yaw moment (N m) about the pivot,
    each with its rate — the BogieFrame's ``carbody.F`` and ``carbody.M``.
    Outputs: the motion of the car body's centre of mass, and the lateral
    displacement at each pivot (what the frames take as ``carbody.y``), as
    Taylor triples.
    """

    INPUTS = [n for k in (1, 2) for n in (*rate(f"bogie{k}.F"), *rate(f"bogie{k}.M"))]
    LINEAR = OUTPUTS = [*kin("y"), *kin("psi"), *kin("pivot1.y"), *kin("pivot2.y")]
    DOCS = {
        **{f"bogie{k}.F": ("N", f"secondary suspension lateral force of bogie {k} on the car body at its pivot")
           for k in (1, 2)},
        **{f"bogie{k}.M": ("N.m", f"secondary suspension yaw moment of bogie {k} on the car body about its pivot")
           for k in (1, 2)},
        "y": ("m", "lateral displacement of the car body's centre of mass"),
        "psi": ("rad", "yaw angle of the car body"),
        **{f"pivot{k}.y": ("m", f"lateral displacement of the car body at the pivot of bogie {k}") for k in (1, 2)},
    }

    def __init__(self, m_c: float, I_c: float, x_pivots: Sequence[float], numbers: Numbers = PLAIN) -> None:
        self.x_pivots = tuple(_real(x) for x in x_pivots)
        if len(self.x_pivots) != 2:
            raise ValueError(f"x_pivots = {x_pivots}: expected two pivot positions")
        model = Model([Body("carbody", 0.0, m_c, I_c)], [],
                      forces=[ForceInput("carbody", x, f"bogie{k}") for k, x in enumerate(self.x_pivots, start=1)],
                      numbers=numbers)
        lay = Layout(model.n, model.n_prescribed, 2 * len(model.forces))
        pairs = [(lay.f(d).start + 2 * k + c, 4 * k + 2 * c + d) for k in range(2) for c in range(2) for d in range(2)]
        super().__init__(model, _input_map(lay, len(self.INPUTS) + 1, pairs, numbers))

    def output_matrix(self, region: Region, v: float) -> np.ndarray:
        b = self.basis
        rows = [b.point(0, 0.0, d) for d in range(3)] + [b.e(p, 1) for p in ("q", "qd", "qdd")]
        rows += [b.point(0, x, d) for x in self.x_pivots for d in range(3)]
        return np.vstack(rows)


__all__ = ["MAX_AXLES", "CarBodyUnit", "DriveUnitModel", "FrameUnit", "InStepAssessment", "WheelsetUnit",
           "describe_port", "extrema",
           "kin", "rate",
           "shift_inputs", "split_der"]
