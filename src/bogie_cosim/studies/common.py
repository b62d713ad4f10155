"""Common machinery of the paper studies: runs as scenarios, serial execution, CSV, claims.

A study is a list of :class:`Run` (configuration, speed, track, conicity, duration);
each run becomes a scenario file written under ``<out>/scenarios/`` (so every
number can be reproduced with ``bogie-cosim run``), is co-simulated with the FMUs
through the master, and is reduced at once to one CSV row, so memory stays
bounded however many runs a study has. Runs are serial, with a progress bar; a
parameter-sweep runner on Dask is a later issue.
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
from orchestrator.observers import MemoryRecorder

from ..output.files import atomic_write_text, jsonable
from ..output.progress import ProgressBar
from ..run.runner import run_scenario
from ..scenario.load import load_scenario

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
    record: tuple[str, ...] = ()
    tag: str = ""

    @property
    def label(self) -> str:
        speed = (f"{self.ramp[0]:g}-{self.ramp[1]:g}kmh" if self.ramp else f"{self.speed_kmh:g}kmh")
        track = f"{self.irregularity}s{self.seed}" if self.irregularity else "ideal"
        return f"{self.config.label} {speed} lam={self.lambda_e:g} {track}{' ' + self.tag if self.tag else ''}"


def scenario_toml(run: Run, scenarios: Path) -> str:
    """The scenario file of a run (TOML text)."""
    system = (scenarios / SYSTEMS[run.config.case]).resolve()
    lines = [f"# bogie-cosim study run: {run.label}", f'include = "{system.as_posix()}"',
             f'name = "{run.label}"', "", "[simulation]", f"stop = {run.stop!r}", "",
             "[output]", f"interval = {run.output_interval!r}"]
    if run.record:
        lines.append("variables = [" + ", ".join(f'"{v}"' for v in run.record) + "]")
    lines += ["", "[speed]"]
    if run.ramp:
        lines += [f"from_kmh = {run.ramp[0]!r}", f"to_kmh = {run.ramp[1]!r}", f"start_s = {run.ramp[2]!r}",
                  f"duration_s = {run.ramp[3]!r}"]
    else:
        lines.append(f"kmh = {run.speed_kmh!r}")
    if run.irregularity:
        lines += ["", "[track]", f'irregularity = "{run.irregularity}"', f"seed = {run.seed}"]
    lines += ["", "[parameters]", f"lambda_e = {run.lambda_e!r}"]
    if run.y0:
        lines += ["", "[instances.wheelset_front.parameters]", f"y0 = {run.y0!r}"]
    p = BogieParams()
    if run.config.case == "flexible":
        front, rear = run.config.drives()
        for name, d in (("drive_front", front), ("drive_rear", rear)):
            lines += ["", f"[instances.{name}.parameters]", f"f_y = {d.f_y!r}", f"xi_y = {d.xi_y!r}",
                      f"m_d = {d.m_d!r}", f"I_d = {d.I_d!r}"]
    elif run.config.case == "rigid":
        front, rear = run.config.drives()
        rf = rigid_frame(p.m_f, p.I_f, [(front, p.b), (rear, -p.b)])
        lines += ["", "[instances.frame.parameters]", f"m_f = {rf.mass!r}", f"I_f = {rf.inertia!r}",
                  f"x_cm = {rf.x_cm!r}"]
    return "\n".join(lines) + "\n"


Reducer = Callable[[Run, dict[str, Any], MemoryRecorder | None], dict[str, Any]]


def run_all(runs: Sequence[Run], opts: StudyOptions, name: str, reduce: Reducer,
            memory: bool = False) -> list[dict[str, Any]]:
    """Co-simulate every run in order and reduce each to a row (failed runs get status "failed")."""
    models: dict = {}
    rows = []
    scen_dir = opts.out / "scenarios"
    bar = ProgressBar(len(runs), name, enabled=opts.progress, unit="run")
    try:
        for k, run in enumerate(runs):
            path = scen_dir / f"{name}_{k:03d}.toml"
            atomic_write_text(path, scenario_toml(run, opts.scenarios))
            scenario = load_scenario(path, fmu_dir=opts.fmu_dir)
            try:
                _, summary, mem = run_scenario(scenario, None, progress=False, memory=memory, models=models)
                row = reduce(run, summary, mem)
                row["status"] = "ok"
            except SimulationFailed as e:
                row = {"status": "failed", "error": str(e)}
            rows.append({"run": k, "label": run.label, **row})
            bar.update(k + 1, len(runs))
    finally:
        bar.close()
        for model in models.values():
            model.close()
    return rows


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
    """A claim of the paper, our number beside it, and whether it holds by the stated criterion."""

    figure: str
    paper: str
    ours: str
    criterion: str
    holds: bool | None
    numbers: dict[str, Any] = field(default_factory=dict)


def write_claims(path: Path, claims: list[Claim]) -> Path:
    """claims.json with every claim and its numbers."""
    data = [{"figure": c.figure, "paper": c.paper, "ours": c.ours, "criterion": c.criterion,
             "holds": None if c.holds is None else bool(c.holds), "numbers": jsonable(c.numbers)} for c in claims]
    return atomic_write_text(path, json.dumps(data, indent=2) + "\n")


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
