"""Common machinery of the paper studies: runs as scenarios, serial execution, CSV, claims.

A study is a list of :class:`Run` (configuration, speed, track, conicity, duration);
each run is its system file plus typed changes (:func:`run_changes`), co-simulated
on the sweep engine (worker processes, resume, failed runs kept; its results.csv
under ``<out>/sweeps/<name>/`` lists every run's changes, so every number can be
reproduced with ``bogie-cosim run SYSTEM --set ...``), and is reduced on its
worker to one CSV row, so memory stays bounded however many runs a study has.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bogie_core.bogie import bogie_model, rigid_frame
from bogie_core.linear import least_damped_oscillatory
from bogie_core.parameters import BogieParams, ModalDrive
from orchestrator.execution import SimulationFailed

from ..output.files import atomic_write_text, jsonable
from ..scenario.vehicle import Vehicle
from .places import FRAME, FRONT_WHEELSET, PlacedMemory, Signal, drives, names, parameter, placed, vehicle_of_file
from .study_points import StudyPoint, run_study

#: System file of each bogie case, relative to the scenarios directory.
SYSTEMS = {"flexible": "systems/bogie.toml", "none": "systems/bogie_no_drive.toml",
           "rigid": "systems/bogie_no_drive.toml"}
#: The paper's figures are on AAR class 5 track (= FRA class 5).
TRACK = "FRA5"


@dataclass
class StudyOptions:
    """Where to write, where the scenarios and FMUs are, and how thorough to be."""

    out: Path
    scenarios: Path = Path("scenarios")
    fmu_dir: Path = Path("fmus")
    quick: bool = False
    progress: bool = True
    workers: int = 1  # sweep-engine worker processes
    resume: bool = False  # keep the runs an earlier, interrupted run of the study finished


@dataclass(frozen=True)
class Config:
    """A bogie configuration: "none" (no drive), "rigid" (drives fixed to the frame) or
    "flexible" with modal drives ``front``/``rear`` = (f_y Hz, ξ_y)."""

    case: str
    front: tuple[float, float] | None = None
    rear: tuple[float, float] | None = None

    @property
    def label(self) -> str:
        if self.case != "flexible":
            return {"none": "no drive", "rigid": "rigid drive"}[self.case]
        (ff, xf), (fr, xr) = self.front, self.rear or self.front
        if (ff, xf) == (fr, xr):
            return f"f_y={ff:g}Hz xi={xf:g}"
        return f"f_y={ff:g}/{fr:g}Hz xi={xf:g}/{xr:g}"

    def drives(self) -> tuple[ModalDrive, ModalDrive]:
        """The modal drives (defaults for the non-flexible cases, where they only set the lumped mass)."""
        front = ModalDrive(*self.front) if self.front else ModalDrive()
        rear = ModalDrive(*self.rear) if self.rear else front
        return front, rear

    def model(self, p: BogieParams):
        """The monolithic model of this configuration (for the linear analysis)."""
        front, rear = self.drives()
        return bogie_model(p, self.case, front, rear)


def flexible(f_front: float, xi_front: float = 0.3, f_rear: float | None = None,
             xi_rear: float | None = None) -> Config:
    """A flexible configuration; the rear drive defaults to the front one."""
    rear = (f_rear if f_rear is not None else f_front, xi_rear if xi_rear is not None else xi_front)
    return Config("flexible", (f_front, xi_front), rear)


NO_DRIVE = Config("none")
RIGID = Config("rigid")


@dataclass(frozen=True)
class Run:
    """One co-simulation run.

    ``speed_kmh`` is constant unless ``ramp`` = (from_kmh, to_kmh, start_s, duration_s);
    ``irregularity`` "" is ideal track; ``y0`` (m) displaces the front wheelset at t = 0.
    """

    config: Config
    speed_kmh: float
    stop: float
    lambda_e: float = 0.15
    irregularity: str = ""
    seed: int = 1
    y0: float = 0.0
    ramp: tuple[float, float, float, float] | None = None
    output_interval: float = 0.01
    record: tuple[Signal, ...] = ()
    tag: str = ""

    @property
    def label(self) -> str:
        speed = (f"{self.ramp[0]:g}-{self.ramp[1]:g}kmh" if self.ramp else f"{self.speed_kmh:g}kmh")
        track = f"{self.irregularity}s{self.seed}" if self.irregularity else "ideal"
        return f"{self.config.label} {speed} lam={self.lambda_e:g} {track}{' ' + self.tag if self.tag else ''}"


def run_changes(run: Run, vehicle: Vehicle) -> dict[str, Any]:
    """The typed changes of a run to its system file (:data:`SYSTEMS`, whose ``vehicle`` places the units):
    name, duration, output, speed, track, conicity, initial displacement and the drives (modal
    parameters, or lumped into the frame)."""
    c: dict[str, Any] = {"name": run.label, "simulation.stop": run.stop, "output.interval": run.output_interval}
    if run.record:
        c["output.variables"] = names(run.record, vehicle)
    if run.ramp:
        c |= dict(zip(("speed.from_kmh", "speed.to_kmh", "speed.start_s", "speed.duration_s"), run.ramp))
    else:
        c["speed.kmh"] = run.speed_kmh
    if run.irregularity:
        c |= {"track.irregularity": run.irregularity, "track.seed": run.seed}
    c["parameters.lambda_e"] = run.lambda_e
    if run.y0:
        c[parameter(FRONT_WHEELSET, vehicle, "y0")] = run.y0
    front, rear = run.config.drives()
    if run.config.case == "flexible":
        for place, d in zip(drives(vehicle), (front, rear), strict=True):
            c |= {parameter(place, vehicle, k): getattr(d, k) for k in ("f_y", "xi_y", "m_d", "I_d")}
    elif run.config.case == "rigid":
        p = BogieParams()
        rf = rigid_frame(p.m_f, p.I_f, [(front, p.b), (rear, -p.b)])
        c |= {parameter(FRAME, vehicle, "m_f"): rf.mass, parameter(FRAME, vehicle, "I_f"): rf.inertia,
              parameter(FRAME, vehicle, "x_cm"): rf.x_cm}
    return c


#: ``reduce(run, summary, recorded signals by place or None)`` -> the run's row
Reducer = Callable[[Run, dict[str, Any], PlacedMemory | None], dict[str, Any]]


@dataclass(frozen=True)
class RunReducer:
    """A study's ``reduce(run, summary, recorder)`` on the sweep engine's workers (``reduce`` must be
    picklable: a module-level function or a :func:`functools.partial` of one); ``runs`` by label."""

    reduce_run: Reducer
    runs: dict[str, Run]
    memory: bool = False

    def observers(self, scenario) -> list:
        return []

    def reduce(self, changes, scenario, result, summary, mem, observers) -> dict[str, Any]:
        row = self.reduce_run(self.runs[changes["name"]], summary, placed(mem, scenario.vehicle))
        row["status"] = "ok"
        return row

    def failed(self, changes, scenario, error, observers) -> dict[str, Any] | None:
        return {"status": "failed", "error": str(error)} if isinstance(error, SimulationFailed) else None


def run_all(runs: Sequence[Run], opts: StudyOptions, name: str, reduce: Reducer,
            memory: bool = False) -> list[dict[str, Any]]:
    """Co-simulate every run on the sweep engine (:func:`~.engine.run_study`, into
    ``<out>/sweeps/<name>/``) and reduce each to a row, in order (failed runs get status "failed")."""
    points = []
    for run in runs:
        path = opts.scenarios / SYSTEMS[run.config.case]
        points.append(StudyPoint.of(path, run_changes(run, vehicle_of_file(path))))
    reducer = RunReducer(reduce, {run.label: run for run in runs}, memory)
    rows = run_study(name, points, reducer, opts.out, opts.fmu_dir, workers=opts.workers, resume=opts.resume,
                     progress=opts.progress)
    return [{"run": k, "label": run.label, **row} for k, (run, row) in enumerate(zip(runs, rows))]


def assessment_row(summary: dict[str, Any]) -> dict[str, Any]:
    """The assessment numbers of a run as flat CSV columns (front axle first)."""
    H = summary["max_abs_track_shift_force_kN"]
    H2 = summary["track_shift_force_2m_max_kN"]
    return {"H_front_kN": H[0], "H_rear_kN": H[-1], "H_max_kN": max(H),
            "H2m_front_kN": H2[0], "H2m_rear_kN": H2[-1], "H2m_max_kN": max(H2),
            "frame_y_mm": summary["max_abs_frame_lateral_mm"], "frame_psi_mrad": summary["max_abs_frame_yaw_mrad"],
            "drive_rel_mm": summary["max_abs_drive_relative_mm"], "prudhomme_kN": summary["prudhomme_limit_kN"]}


def hunting_frequency(config: Config, speed_kmh: float, lambda_e: float = 0.15) -> float:
    """Frequency (Hz) of the least-damped oscillatory mode of the linear model (docs/model.md §7)."""
    model = config.model(BogieParams(lambda_e=lambda_e))
    return least_damped_oscillatory(model, speed_kmh / 3.6).frequency_hz


def write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    """Rows as CSV (columns: the union of the keys in first-seen order), atomically."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns)
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _fmt(v) for k, v in row.items()})
    return atomic_write_text(path, buf.getvalue())


def _fmt(v: Any) -> Any:
    return f"{v:.6g}" if isinstance(v, float) else v


@dataclass
class Claim:
    """A claim of the paper, our number beside it, and whether it holds by the stated criterion.

    ``holds`` is None for numbers the paper only reports (no claim to test). A study makes
    the first six fields; ``bogie-cosim reproduce`` adds its ``id``, the sentence that
    ``explanation`` gives why, and, for a comparison of configurations at a running speed,
    the ``operating_point`` (each one's speed against its linear critical speed) and the wheel–rail
    ``contact`` model the claim's numbers come from ("conicity", or the profiles of a profile contact).
    """

    figure: str
    paper: str
    ours: str
    criterion: str
    holds: bool | None
    numbers: dict[str, Any] = field(default_factory=dict)
    id: str = ""
    explanation: str = ""
    operating_point: str = ""
    contact: str = "conicity"

    @property
    def verdict(self) -> str:
        return "reported" if self.holds is None else ("holds" if self.holds else "does not hold")

    def study_dict(self) -> dict[str, Any]:
        """The claim as a study writes it (``<name>_claims.json``)."""
        return {"figure": self.figure, "paper": self.paper, "ours": self.ours, "criterion": self.criterion,
                "holds": None if self.holds is None else bool(self.holds), "numbers": jsonable(self.numbers)}

    def as_dict(self) -> dict[str, Any]:
        """The claim with its verdict, as ``reproduce`` writes it (claims.json)."""
        return {"id": self.id, "figure": self.figure, "paper": self.paper, "ours": self.ours,
                "criterion": self.criterion, "holds": None if self.holds is None else bool(self.holds),
                "explanation": self.explanation, "numbers": jsonable(self.numbers),
                "operating_point": self.operating_point, "contact": self.contact, "verdict": self.verdict}


def write_claims(path: Path, claims: list[Claim]) -> Path:
    """claims.json with every claim and its numbers."""
    return atomic_write_text(path, json.dumps([c.study_dict() for c in claims], indent=2) + "\n")


def claims_table(claims: list[Claim]) -> str:
    """A Markdown table of the claims."""
    lines = ["| figure | paper's claim | our number | criterion | holds |", "|---|---|---|---|---|"]
    for c in claims:
        verdict = "n/a" if c.holds is None else ("yes" if c.holds else "no")
        lines.append(f"| {c.figure} | {c.paper} | {c.ours} | {c.criterion} | {verdict} |")
    return "\n".join(lines) + "\n"


def slug(text: str) -> str:
    """``text`` as a file-name part: letters, digits and '_' only."""
    return "".join(ch if ch.isalnum() else "_" for ch in text).strip("_")


def ok(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows of the runs that completed."""
    return [r for r in rows if r.get("status") == "ok"]


def mean_over_seeds(rows: list[dict[str, Any]], keys: Sequence[str], by: Sequence[str],
                    spread: bool = False) -> list[dict[str, Any]]:
    """Average ``keys`` over the runs that share the values of ``by`` (e.g. over track seeds).

    With ``spread``, each key k also gets ``k_sd`` (sample standard deviation,
    0 for one run), ``k_min`` and ``k_max`` over the runs.
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in ok(rows):
        groups.setdefault(tuple(r[b] for b in by), []).append(r)
    out = []
    for key, rs in groups.items():
        row = dict(zip(by, key))
        row["n_seeds"] = len(rs)
        for k in keys:
            if spread:
                stats = spread_of([r[k] for r in rs])
                row |= {k: stats["mean"], **{f"{k}_{s}": stats[s] for s in ("sd", "min", "max")}}
            else:
                row[k] = sum(r[k] for r in rs) / len(rs)
        out.append(row)
    return out


def spread_of(values: Sequence[float]) -> dict[str, float]:
    """mean, sd (sample standard deviation; 0 for one value), min and max of ``values`` (NaN if none)."""
    n = len(values)
    if not n:
        return dict.fromkeys(("mean", "sd", "min", "max"), math.nan)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "sd": sd, "min": min(values), "max": max(values)}


def errorbar(ax, rows: Sequence[dict[str, Any]], x: str, key: str, fmt: str, label: str, scale: float = 1.0,
             color: str | None = None) -> None:
    """Plot :func:`mean_over_seeds` rows (``spread=True``): ``key`` against ``x`` × ``scale``, error bars ± one
    standard deviation over the seeds; missing values are gaps."""
    def nan(v):
        return math.nan if v is None else v

    ax.errorbar([r[x] * scale for r in rows], [nan(r.get(key)) for r in rows],
                yerr=[nan(r.get(f"{key}_sd")) for r in rows], fmt=fmt, color=color, ms=4, capsize=2, label=label)
