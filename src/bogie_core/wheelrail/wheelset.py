"""Forces of real wheel and rail profiles on a wheelset (docs/contact.md §8): the profile contact law.

From a contact-geometry table over the lateral displacement y (m) of the wheelset against the
track — rolling-radius difference Δr(y) and contact angles γ_l(y), γ_r(y) (track frame, the roll
included), optionally the creep coefficients of each wheel from Hertz — the lateral force F (N)
and the yaw moment M (N m) on the wheelset at y, ψ, ẏ, ψ̇ and speed v. Per wheel (equal vertical
wheel loads Q = P_0/2, normal force N = Q / cos γ, creep forces in the track plane, lever arm l_0
of the longitudinal ones, wheel speed ω = v / r_0):

    ν_x,l = -Δr / (2 r_0) - l_0 ψ̇ / v,   ν_x,r = -ν_x,l,   ν_y = ẏ / v - ψ
    (F_x, F_y) = -(f_ξ ν_x, f_η ν_y)              linear Kalker, or
               = Polach(f_ξ, f_η, μN; ν_x, ν_y)   (polach.translational_forces, no spin)
    F = F_y,l + F_y,r + Q (tan γ_r - tan γ_l)                 (normal forces: gravitational stiffness)
    M = l_0 (F_x,r - F_x,l) + Q l_0 (tan γ_l + tan γ_r) ψ     (gravitational yaw stiffness)

Flange contact is the steep part of the same table (large γ and Δr); there is no flange spring.
A coned wheel (conicity λ) on knife-edge rails turns this into docs/model.md §3 with
k_gy ≈ P_0 λ / l_0 and k_gψ = -P_0 λ l_0. :meth:`ProfileContactLaw.linearised` is the linear law
about the centred position at the equivalent conicity of a stated amplitude (EN 15302).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..contact import ContactLaw
from .conicity import equivalent_conicity
from .geometry import GEOMETRY_COLUMNS, ContactGeometry, Track, contact_geometry
from .hertz import POISSON, YOUNG, hertz_ellipse
from .kalker import creep_coefficients
from .polach import translational_forces
from .profiles import ProfileError

#: Creep laws of the profile model.
CREEP_LAWS = ("linear", "polach")
#: Steel's shear modulus, Pa.
SHEAR_MODULUS = YOUNG / (2.0 * (1.0 + POISSON))
#: Smallest lateral relative curvature of a Hertz contact as a fraction of the rolling one: a
#: nearly conformal contact (B → 0) is treated as this elongated ellipse (docs/contact.md §6).
MIN_CURVATURE_RATIO = 0.02
#: Half width (m) of the central differences of :meth:`ProfileContactLaw.centred`.
CENTRED_DY = 1e-6
#: Nodes of the describing-function integrals of :meth:`ProfileContactLaw.linearised`.
_HARMONIC_NODES = 256

#: Columns of a contact table that every law table has (the contact_geometry.csv of ``bogie-cosim contact``).
TABLE_COLUMNS = ("y_m", "delta_r_m", "gamma_left_rad", "gamma_right_rad")
#: Optional columns of a law table (:meth:`ProfileContactLaw.to_csv`): tan γ, creep coefficients and
#: normal forces per wheel (N).
LAW_COLUMNS = ("tan_gamma_left", "tan_gamma_right", "f_xi_left_N", "f_xi_right_N", "f_eta_left_N",
               "f_eta_right_N", "N_left_N", "N_right_N")
_PI, _hypot, _atan = math.pi, math.hypot, math.atan
# columns of the interpolated table rows
_DR, _TL, _TR, _FXL, _FXR, _FEL, _FER, _NL, _NR = range(9)


class ContactTableError(ProfileError):
    """A contact-geometry table that the profile contact law cannot use (one line, naming it)."""


@dataclass(frozen=True, eq=False)  # compared and hashed by identity: it holds arrays
class ProfileContactLaw:
    """The profile contact law of one wheelset (module docstring).

    ``columns`` rows over the strictly increasing ``y`` (m): Δr (m), tan γ_l, tan γ_r, f_ξ,l,
    f_ξ,r, f_η,l, f_η,r (N) and the normal forces N_l, N_r (N). ``axle_load`` P_0 (N), lever
    arm ``l_0`` and rolling radius ``r_0`` (m), ``creep`` "linear" or "polach" with friction ``mu``.
    """

    y: np.ndarray
    columns: np.ndarray
    axle_load: float
    l_0: float
    r_0: float
    creep: str = "linear"
    mu: float = 0.4
    name: str = "profile"
    _uniform: bool = field(init=False, repr=False, compare=False)
    _lists: tuple = field(init=False, repr=False, compare=False)
    _constants: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.creep not in CREEP_LAWS:
            raise ContactTableError(f"creep = {self.creep!r}: expected one of {', '.join(CREEP_LAWS)}")
        for key in ("axle_load", "l_0", "r_0", "mu"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise ContactTableError(f"{self.name}: {key} = {value!r}: expected a number > 0")
        dy = np.diff(self.y)
        if self.y.size < 3 or np.any(dy <= 0) or not self.y[0] < 0.0 < self.y[-1]:
            raise ContactTableError(f"{self.name}: y must increase strictly over at least 3 rows "
                                    "and enclose y = 0")
        if not np.all(np.isfinite(self.columns)):
            raise ContactTableError(f"{self.name}: the table holds a value that is not a finite number")
        object.__setattr__(self, "_uniform", bool(np.allclose(dy, dy[0], rtol=1e-9, atol=0.0)))
        # the table as Python floats, for the fast path of the law (fast_components)
        object.__setattr__(self, "_lists", (self.y.tolist(), *self.columns.tolist()))
        ys, Q = self._lists[0], 0.5 * self.axle_load
        # the constants of fast_components, as its expressions would compute them
        object.__setattr__(self, "_constants", (ys[0], ys[-1], ys[1] - ys[0], len(ys) - 2, 2.0 * self.r_0, self.l_0,
                                                self.mu, Q, Q * self.l_0, self._uniform, self.creep == "linear"))

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_geometry(cls, geometry: ContactGeometry, axle_load: float, creep: str = "linear", mu: float = 0.4,
                      coefficients: tuple[float, float] | None = None, l_0: float | None = None,
                      r_0: float | None = None, name: str = "profile") -> ProfileContactLaw:
        """The law of a computed geometry table. ``coefficients`` (f_ξ, f_η per wheel, N) fixes the
        creep coefficients; without it they follow per row from the Hertz ellipse of the contact
        (curvatures of the table, N = Q / cos γ) and Kalker's table. ``l_0`` defaults to the table's
        half contact distance e, ``r_0`` to the rolling radius of the centred wheelset."""
        g = geometry
        Q = 0.5 * axle_load
        normals = [Q / np.cos(w.angle) for w in (g.left, g.right)]
        if coefficients is None:
            (fxl, fel), (fxr, fer) = (_hertz_coefficients(w, n, name) for w, n in zip((g.left, g.right), normals))
        else:
            fxl = fxr = np.full(g.y.size, float(coefficients[0]))
            fel = fer = np.full(g.y.size, float(coefficients[1]))
        centred = float(np.interp(0.0, g.y, 0.5 * (g.left.radius + g.right.radius)))
        cols = np.vstack([g.delta_r, np.tan(g.left.angle), np.tan(g.right.angle), fxl, fxr, fel, fer, *normals])
        return cls(np.asarray(g.y, float), cols, axle_load, l_0 or g.half_distance, r_0 or centred, creep, mu, name)

    @classmethod
    def from_track(cls, track: Track, axle_load: float, y_max: float = 15e-3, y_step: float = 0.05e-3,
                   **options) -> ProfileContactLaw:
        """The law of ``track`` (wheel and rail profiles, gauge, inclination, r_0) on its geometry table
        over ±``y_max`` at ``y_step`` (m); ``options`` as :meth:`from_geometry`."""
        n = round(y_max / y_step)
        return cls.from_geometry(contact_geometry(track, np.arange(-n, n + 1) * y_step), axle_load, **options)

    @classmethod
    def from_csv(cls, path: Path | str, axle_load: float, coefficients: tuple[float, float], l_0: float,
                 r_0: float, creep: str = "linear", mu: float = 0.4) -> ProfileContactLaw:
        """The law of a table in the ``contact_geometry.csv`` format of ``bogie-cosim contact``
        (columns y_m, delta_r_m, gamma_left_rad, gamma_right_rad used; the others may be absent),
        extended by the optional columns of :data:`LAW_COLUMNS` that :meth:`to_csv` writes: tan γ
        per wheel (else the tan of the angle), the creep coefficients f_ξ, f_η per wheel (N; else the
        given ``coefficients`` (f_ξ, f_η)) and the normal forces (N; else Q / cos γ, Q = P_0/2)."""
        path = Path(path)
        try:
            lines = path.read_text().splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise ContactTableError(f"{path}: cannot read the contact table ({exc.__class__.__name__})") from None
        if not lines:
            raise ContactTableError(f"{path}: empty contact table")
        header = [h.strip() for h in lines[0].split(",")]
        missing = [c for c in TABLE_COLUMNS if c not in header]
        if missing:
            raise ContactTableError(f"{path}: missing column(s) {', '.join(missing)} (the format of "
                                    f"contact_geometry.csv: {', '.join(GEOMETRY_COLUMNS)})")
        optional = [c for c in LAW_COLUMNS if c in header]
        idx = [header.index(c) for c in (*TABLE_COLUMNS, *optional)]
        rows = []
        for k, line in enumerate(lines[1:], start=2):
            if not line.strip():
                continue
            cells = line.split(",")
            try:
                rows.append([float(cells[i]) for i in idx])
            except (ValueError, IndexError):
                raise ContactTableError(f"{path}: line {k} is not a row of {len(header)} numbers") from None
        a = np.array(rows, dtype=float).reshape(-1, len(idx))
        got = {c: a[:, j] for j, c in enumerate((*TABLE_COLUMNS, *optional))}
        n = a.shape[0]
        Q = 0.5 * axle_load

        def column(name: str, default):
            return got[name] if name in got else default()

        cols = [got["delta_r_m"],
                column("tan_gamma_left", lambda: np.tan(got["gamma_left_rad"])),
                column("tan_gamma_right", lambda: np.tan(got["gamma_right_rad"])),
                column("f_xi_left_N", lambda: np.full(n, float(coefficients[0]))),
                column("f_xi_right_N", lambda: np.full(n, float(coefficients[0]))),
                column("f_eta_left_N", lambda: np.full(n, float(coefficients[1]))),
                column("f_eta_right_N", lambda: np.full(n, float(coefficients[1]))),
                column("N_left_N", lambda: Q / np.cos(got["gamma_left_rad"])),
                column("N_right_N", lambda: Q / np.cos(got["gamma_right_rad"]))]
        return cls(got["y_m"], np.vstack(cols), axle_load, l_0, r_0, creep, mu, str(path))

    def to_csv(self, path: Path | str) -> None:
        """Write the law's table (:meth:`to_csv_text`) to ``path``."""
        Path(path).write_text(self.to_csv_text())

    def to_csv_text(self) -> str:
        """The law's table: y_m, delta_r_m, the contact angles gamma_left_rad, gamma_right_rad (atan of
        the law's tan γ) and :data:`LAW_COLUMNS`, every number as repr (17 significant digits):
        :meth:`from_csv` of it rebuilds the same columns bit for bit."""
        c = self.columns
        table = [self.y, c[_DR], np.arctan(c[_TL]), np.arctan(c[_TR]), c[_TL], c[_TR], *c[_FXL:]]
        head = ",".join((*TABLE_COLUMNS, *LAW_COLUMNS))
        return head + "\n" + "".join(",".join(repr(float(x)) for x in row) + "\n" for row in np.array(table).T)

    # -- evaluation ----------------------------------------------------------------------------
    def row(self, y: float) -> np.ndarray:
        """The table's columns at y (m), linear between rows; beyond the table ContactTableError
        (the wheelset has climbed off the tabulated range: flange climbing or a too short table)."""
        ys = self.y
        if not ys[0] <= y <= ys[-1]:
            raise ContactTableError(f"{self.name}: lateral displacement y = {y * 1e3:.4g} mm is outside the "
                                    f"contact table ({ys[0] * 1e3:g} .. {ys[-1] * 1e3:g} mm)")
        if self._uniform:
            u = (y - ys[0]) / (ys[1] - ys[0])
            k = min(int(u), ys.size - 2)
            w = u - k
        else:
            k = min(int(np.searchsorted(ys, y, side="right")) - 1, ys.size - 2)
            w = (y - ys[k]) / (ys[k + 1] - ys[k])
        c = self.columns
        return c[:, k] * (1.0 - w) + c[:, k + 1] * w

    def wheel_forces(self, y: float, yd: float, psi: float, psid: float, v: float):
        """Per wheel (F_x, F_y) of the creep forces (N), left then right, and the table row at y."""
        c = self.row(y)
        nu_xl = -c[_DR] / (2.0 * self.r_0) - self.l_0 * psid / v
        nu_y = yd / v - psi
        if self.creep == "linear":
            left = (-c[_FXL] * nu_xl, -c[_FEL] * nu_y)
            right = (c[_FXR] * nu_xl, -c[_FER] * nu_y)
        else:
            left = translational_forces(c[_FXL], c[_FEL], self.mu * c[_NL], nu_xl, nu_y)
            right = translational_forces(c[_FXR], c[_FER], self.mu * c[_NR], -nu_xl, nu_y)
        return left, right, c

    def components(self, y: float, yd: float, psi: float, psid: float,
                   v: float) -> tuple[float, float, float, float]:
        """(F_creep, M_creep, F_normal, M_normal): the creep forces' and the normal forces' lateral
        force (N) and yaw moment (N m) on the wheelset (arguments as :meth:`forces`)."""
        (fxl, fyl), (fxr, fyr), c = self.wheel_forces(y, yd, psi, psid, v)
        Q = 0.5 * self.axle_load
        return (float(fyl + fyr), float(self.l_0 * (fxr - fxl)), float(Q * (c[_TR] - c[_TL])),
                float(Q * self.l_0 * (c[_TL] + c[_TR]) * psi))

    def fast_components(self, y: float, yd: float, psi: float, psid: float,
                        v: float) -> tuple[float, float, float, float]:
        """Fast path of :meth:`components` (same values, same arguments and units): the table row, the
        creepages and the forces of :meth:`row` and :meth:`wheel_forces` inlined on Python floats instead
        of 9-element numpy rows, and Polach's forces (:func:`~.polach.translational_forces`) inlined, about
        5× faster; tests/core/test_profile_contact.py checks it against :meth:`components` over a grid that
        includes the flange rows (bit for bit)."""
        ys, dr, tl, tr, fxl, fxr, fel, fer, nl, nr = self._lists
        y_lo, y_hi, dy, last, two_r0, l_0, mu, Q, Q_l0, uniform, linear = self._constants
        if not y_lo <= y <= y_hi:
            self.row(y)  # raises the one-line error
        if uniform:
            u = (y - y_lo) / dy
            k = int(u)
            if k > last:
                k = last
            w = u - k
        else:
            k = bisect.bisect_right(ys, y) - 1
            if k > last:
                k = last
            w = (y - ys[k]) / (ys[k + 1] - ys[k])
        a, j = 1.0 - w, k + 1
        nu_xl = -(dr[k] * a + dr[j] * w) / two_r0 - l_0 * psid / v
        nu_y = yd / v - psi
        c_fxl, c_fxr = fxl[k] * a + fxl[j] * w, fxr[k] * a + fxr[j] * w
        c_fel, c_fer = fel[k] * a + fel[j] * w, fer[k] * a + fer[j] * w
        if linear:
            fx_l, fy_l = -c_fxl * nu_xl, -c_fel * nu_y
            fx_r, fy_r = c_fxr * nu_xl, -c_fer * nu_y
        else:  # polach.translational_forces of both wheels, inlined (|(ν_x, ν_y)| is the same for both)
            s = _hypot(nu_xl, nu_y)
            if s == 0.0:
                fx_l = fy_l = fx_r = fy_r = 0.0
            else:
                mu_n = mu * (nl[k] * a + nl[j] * w)
                eps = _PI * _hypot(c_fxl * nu_xl, c_fel * nu_y) / (4.0 * mu_n)
                f = 2.0 * mu_n / _PI * (eps / (1.0 + eps * eps) + _atan(eps))
                fx_l, fy_l = -f * nu_xl / s, -f * nu_y / s
                nu_xr = -nu_xl
                mu_n = mu * (nr[k] * a + nr[j] * w)
                eps = _PI * _hypot(c_fxr * nu_xr, c_fer * nu_y) / (4.0 * mu_n)
                f = 2.0 * mu_n / _PI * (eps / (1.0 + eps * eps) + _atan(eps))
                fx_r, fy_r = -f * nu_xr / s, -f * nu_y / s
        t_l, t_r = tl[k] * a + tl[j] * w, tr[k] * a + tr[j] * w
        return fy_l + fy_r, l_0 * (fx_r - fx_l), Q * (t_r - t_l), Q_l0 * (t_l + t_r) * psi

    def forces(self, y: float, yd: float, psi: float, psid: float, v: float) -> tuple[float, float]:
        """Lateral force F (N) and yaw moment M (N m) of both contacts on the wheelset at the relative
        lateral displacement y (m) and velocity ẏ (m/s), yaw ψ (rad), yaw rate ψ̇ (rad/s), speed v (m/s)."""
        F_c, M_c, F_n, M_n = self.components(y, yd, psi, psid, v)
        return F_c + F_n, M_c + M_n

    def normal_forces(self, y: float) -> tuple[float, float]:
        """Normal forces N_l, N_r (N) of both wheels at y (m)."""
        c = self.row(y)
        return float(c[_NL]), float(c[_NR])

    def track_shift_force(self, y: float, yd: float, psi: float, psid: float, v: float) -> float:
        """Track shift force H = -F (N, positive to +y), the force the wheelset puts on the track."""
        return -self.forces(y, yd, psi, psid, v)[0]

    # -- linearisation ---------------------------------------------------------------------------
    def equivalent_conicity(self, amplitude: float) -> float:
        """λ_e at ``amplitude`` (m) of the table's Δr by EN 15302 (e = l_0, r_0)."""
        return float(equivalent_conicity(self.y, self.columns[_DR], amplitude, self.l_0, self.r_0)[0])

    def centred(self) -> ContactLaw:
        """The law's Jacobian about the centred position (y = ψ = ẏ = ψ̇ = 0) in the form of docs/model.md
        §3: λ = dΔr/dy / 2 and k_gy = -Q d(tan γ_r - tan γ_l)/dy by central differences over
        :data:`CENTRED_DY` (the table's slope, averaged over the two rows beside y = 0 if it is a row),
        k_gψ = -Q l_0 (tan γ_l + tan γ_r) at 0, f_ξ, f_η the mean of both wheels at 0 (for Polach, its
        slope at vanishing creepage along each axis), no flange spring (k_r = 0, δ = 1 m). The exact
        linear part of the profile wheelset unit's exponential integrator (units.WheelsetUnit)."""
        lo, c0, hi = self.row(-CENTRED_DY), self.row(0.0), self.row(CENTRED_DY)
        Q = 0.5 * self.axle_load
        lam = float(hi[_DR] - lo[_DR]) / (4.0 * CENTRED_DY)
        k_gy = -Q * float((hi[_TR] - hi[_TL]) - (lo[_TR] - lo[_TL])) / (2.0 * CENTRED_DY)
        k_gpsi = -Q * self.l_0 * float(c0[_TL] + c0[_TR])
        f_xi, f_eta = 0.5 * float(c0[_FXL] + c0[_FXR]), 0.5 * float(c0[_FEL] + c0[_FER])
        return ContactLaw(f_xi, f_eta, self.l_0, self.r_0, lam, k_gy, k_gpsi, 0.0, 1.0, 0.0)

    def linearised(self, amplitude: float) -> ContactLaw:
        """The linear law of docs/model.md §3 about the centred position for a lateral oscillation of
        ``amplitude`` ŷ (m): λ_e by EN 15302 at ŷ; k_gy the describing-function gain of the normal
        forces' lateral component over y = ŷ sin θ; k_gψ = -Q l_0 ⟨tan γ_l + tan γ_r⟩ over the same
        cycle; f_ξ, f_η the mean of both wheels at y = 0; no flange spring (k_r = 0)."""
        lam = self.equivalent_conicity(amplitude)
        theta = 2.0 * math.pi * (np.arange(_HARMONIC_NODES) + 0.5) / _HARMONIC_NODES
        rows = np.array([self.row(amplitude * math.sin(t)) for t in theta]).T
        Q = 0.5 * self.axle_load
        lateral = Q * (rows[_TR] - rows[_TL])
        k_gy = -2.0 * float(np.mean(lateral * np.sin(theta))) / amplitude
        k_gpsi = -Q * self.l_0 * float(np.mean(rows[_TL] + rows[_TR]))
        c0 = self.row(0.0)
        f_xi, f_eta = 0.5 * (c0[_FXL] + c0[_FXR]), 0.5 * (c0[_FEL] + c0[_FER])
        return ContactLaw(float(f_xi), float(f_eta), self.l_0, self.r_0, lam, k_gy, k_gpsi,
                          0.0, math.inf, 0.0)


def _hertz_coefficients(wheel, normal: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """f_ξ, f_η (N) per row of one wheel's contact: Hertz ellipse (relative curvatures A = cos γ/(2r),
    B = (k_wheel + k_rail)/2, floored at :data:`MIN_CURVATURE_RATIO` A) and Kalker's C11, C22."""
    A = 0.5 * wheel.rolling_curvature
    B = np.maximum(0.5 * (wheel.wheel_curvature + wheel.rail_curvature), MIN_CURVATURE_RATIO * A)
    fx, fe = np.empty(normal.size), np.empty(normal.size)
    cache: dict[tuple[float, float, float], tuple[float, float]] = {}
    for k in range(normal.size):
        key = (float(A[k]), float(B[k]), float(normal[k]))
        if key not in cache:
            e = hertz_ellipse(*key)
            ratio = min(max(e.a / e.b, 0.1), 10.0)  # Kalker's table range
            b = e.a / ratio
            f_xi, f_eta, _ = creep_coefficients(e.a, b, SHEAR_MODULUS, POISSON)
            cache[key] = (f_xi * e.b / b, f_eta * e.b / b)  # G a b C at the true a b
        fx[k], fe[k] = cache[key]
    return fx, fe
