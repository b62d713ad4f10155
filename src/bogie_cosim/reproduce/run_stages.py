"""Run the stages of ``bogie-cosim reproduce`` (in this process or on local worker processes) and
write ``claims.json``, ``reproduce.json`` and ``report.html``.

A stage that fails is recorded with its error (the traceback goes to its log) and the
others go on; the caller exits non-zero at the end. Worker processes are the sweep
runner's :class:`~bogie_cosim.sweep.backends.LocalProcesses` (forked where the platform
can, with matplotlib already imported; one BLAS thread each); a stage whose process dies is
recorded as failed. A stage's sweep points run in its own process with native FMUs, on one worker
process for the stage with pythonfmu FMUs (:func:`stage_points`).
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import traceback
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..output.files import atomic_write_text, open_text, write_json
from ..output.progress import ProgressBar
from ..output.provenance import file_record, inputs_provenance, versions
from ..scenario.load import LOADED, load_scenario
from ..scenario.native_tracks import is_native
from ..scenario.record import scenario_record
from ..studies.study_points import points_here, shared_workers
from .stage import StageContext
from .stages import STAGES, preload, select

LOG = "log.txt"


@dataclass(frozen=True)
class StageTask:
    """What a worker needs to run one stage (picklable)."""

    ctx: StageContext


def run_stage(task: StageTask) -> dict[str, Any]:
    """Run one stage with its output captured in ``<stage>/log.txt``; never raises for a failed stage."""
    ctx = task.ctx
    ctx.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    record: dict[str, Any] = {"name": ctx.name, "status": "ok", "error": None, "pid": os.getpid(),
                              "log": ctx.rel(ctx.out / LOG), "figures": [], "data": [], "verdicts": [], "notes": []}
    with open_text(ctx.out / LOG, "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        LOADED.clear()
        try:
            with stage_points(ctx.fmu_dir):
                output = STAGES[ctx.name].fn(ctx)
            record.update(figures=[asdict(f) for f in output.figures], data=output.data,
                          verdicts=[v.as_dict() for v in output.verdicts], notes=output.notes)
        except (Exception, SystemExit) as e:
            traceback.print_exc()
            record.update(status="failed", error=_one_line(e))
        finally:
            import matplotlib.pyplot as plt

            plt.close("all")
        record["scenarios"] = base_scenarios(list(LOADED), ctx.fmu_dir)
    record["wall_s"] = time.perf_counter() - t0
    return record


def stage_points(fmu_dir: Path) -> contextlib.AbstractContextManager:
    """Where a stage's sweep points run: with native FMUs in the stage's own process
    (:func:`~bogie_cosim.studies.study_points.points_here`: the FMUs loaded once for the process's
    stages, the points' warnings in the stage's log); with pythonfmu FMUs, which put their resources
    on ``sys.path`` and import their slave classes where they load, on one worker process for the
    stage (:func:`~bogie_cosim.studies.study_points.shared_workers`)."""
    return points_here() if is_native(fmu_dir) else shared_workers()


def base_scenarios(files: list[Path], fmu_dir: Path) -> list[dict[str, Any]]:
    """The scenario files a stage read, each as it is on disk (the stage's changes are in the sweep.json
    and summary.json of its folder): file, SHA-256 and resolved parameters
    (:func:`~bogie_cosim.scenario.record.scenario_record`); a file that no longer loads, with the error."""
    records = []
    for path in files:
        try:
            records.append(scenario_record(load_scenario(path, fmu_dir=fmu_dir)))
        except (ValueError, OSError) as e:
            records.append({**file_record(path), "error": _one_line(e)})
    return records


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split()) or "(no message)"
    return f"{type(e).__name__}: {text}"


def _check_inputs(scenarios: Path, fmu_dir: Path, echo) -> str:
    """Validate the scenarios directory; build the FMUs if they are missing or stale. Returns what was done."""
    for system in ("systems/bogie.toml", "systems/bogie_no_drive.toml", "physical_drive_A.toml"):
        if not (scenarios / system).is_file():
            raise ValueError(f"--scenarios {scenarios}: {system} not found")
    from bogie_fmu_base.build import FMUS, build_fmu, up_to_date

    from ..output.fmu_builds import warn_stale_folder

    if is_native(fmu_dir):  # native FMUs (docs/native.md) are built by `bogie-cosim build`, never replaced here
        warn_stale_folder(Path(fmu_dir))  # here: the stages' processes keep their warnings to themselves
        return "native"
    if up_to_date(fmu_dir):
        return "up to date"
    echo(f"reproduce: building the FMUs into {fmu_dir} (missing or older than the sources)")
    for model in FMUS:
        build_fmu(model, fmu_dir)
    return "built"


def reproduce(out: Path, quick: bool = False, stages: list[str] | None = None, workers: int = 2,
              scenarios: Path = Path("scenarios"), fmu_dir: Path = Path("fmus"),
              progress: bool = True) -> dict[str, Any]:
    """Run the stages into ``out`` and write the report; returns the run record (reproduce.json).

    ``workers`` = 1 runs the stages in this process, one after the other.
    """
    if workers < 1:
        raise ValueError(f"--workers = {workers}: expected at least 1")
    names = select(stages, quick)
    out, scenarios, fmu_dir = Path(out).resolve(), Path(scenarios).resolve(), Path(fmu_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    bar = ProgressBar(len(names), "reproduce", enabled=progress, unit="stage")
    echo = bar.write if progress else (lambda text: None)
    started, t0, load0 = datetime.now(UTC), time.perf_counter(), _load()
    fmus = _check_inputs(scenarios, fmu_dir, echo)
    order = sorted(names, key=lambda n: -(STAGES[n].cost_quick if quick else STAGES[n].cost_full))
    tasks = {n: StageTask(StageContext(out, n, quick, scenarios, fmu_dir)) for n in order}
    slots = min(workers, len(order))
    echo(f"reproduce: {len(order)} stage{'s' * (len(order) != 1)} ({'quick' if quick else 'full'}) on "
         + ("this process" if slots == 1 else f"{slots} worker processes") + f" -> {out}")
    results: dict[str, dict[str, Any]] = {}

    def done(record: dict[str, Any]) -> None:
        results[record["name"]] = record
        n_claims = len(record["verdicts"])
        holds = sum(1 for v in record["verdicts"] if v["holds"])
        tail = (f"{n_claims} claim{'s' * (n_claims != 1)}, {holds} hold" if record["status"] == "ok"
                else record["error"])
        echo(f"  [{len(results):2d}/{len(order)}] {record['name']:15s} {record['status']:7s} "
             f"{record['wall_s']:7.1f} s  {tail}")
        bar.update(len(results), len(order))

    try:
        if slots == 1:
            for name in order:
                bar.postfix(f"running {name}")
                done(run_stage(tasks[name]))
        else:
            from ..output.figures import plot_setup

            plot_setup()  # matplotlib and the stage modules imported once, here: the forked stage processes
            preload(order)  # inherit them
            _run_parallel(order, tasks, slots, done, bar)
    except KeyboardInterrupt:
        _finish(out, names, results, quick, workers, started, t0, load0, fmus, interrupted=True, fmu_dir=fmu_dir)
        bar.close()
        raise
    record = _finish(out, names, results, quick, workers, started, t0, load0, fmus, fmu_dir=fmu_dir)
    bar.close()
    return record


def _run_parallel(order: list[str], tasks: dict[str, StageTask], slots: int, done, bar: ProgressBar) -> None:
    from ..sweep.backends import LocalProcesses, WorkerLost

    backend = LocalProcesses(slots, fn=run_stage)
    pending, running = list(order), {}
    try:
        while pending or running:
            while pending and len(running) < slots:  # only as many in flight as workers: submitted = started
                name = pending.pop(0)
                running[backend.submit(tasks[name])] = (name, time.perf_counter())
            bar.postfix("running " + ", ".join(n for n, _ in running.values()))
            for future in backend.wait_any(list(running)):
                name, t_start = running.pop(future)
                try:
                    record = backend.result(future)
                except WorkerLost as e:
                    record = {"name": name, "status": "failed", "error": str(e),
                              "wall_s": time.perf_counter() - t_start, "figures": [], "data": [], "verdicts": [],
                              "notes": [],
                              "log": tasks[name].ctx.rel(tasks[name].ctx.out / LOG)}
                done(record)
    except BaseException:
        backend.close(abort=True)
        raise
    backend.close()


def _finish(out: Path, names: list[str], results: dict[str, dict[str, Any]], quick: bool, workers: int,
            started: datetime, t0: float, load0, fmus: str, interrupted: bool = False,
            fmu_dir: Path | None = None) -> dict[str, Any]:
    """Write claims.json, reproduce.json and report.html from the stages that finished."""
    from .report import render

    stages = []
    for n in names:  # the paper's order
        r = results.get(n) or {"name": n, "status": "interrupted" if interrupted else "not run", "error": None,
                               "wall_s": None, "figures": [], "data": [], "verdicts": [], "notes": [], "log": None}
        stages.append({**r, "title": STAGES[n].title})
    claims = [{"stage": s["name"], **v} for s in stages for v in s["verdicts"]]
    counts = {k: sum(1 for c in claims if c["verdict"] == k) for k in ("holds", "does not hold", "reported")}
    failed = [s["name"] for s in stages if s["status"] == "failed"]
    unfinished = [s["name"] for s in stages if s["status"] in ("interrupted", "not run")]
    record = {
        "command": "bogie-cosim reproduce", "argv": sys.argv[1:],
        "options": {"quick": quick, "workers": workers, "stages": names, "out": str(out)},
        "started": started.isoformat(timespec="seconds"), "wall_s": time.perf_counter() - t0,
        "load_average": {"start": load0, "end": _load()}, "fmus": fmus, "interrupted": interrupted,
        "versions": versions(), "failed_stages": failed, "unfinished_stages": unfinished, "claims": counts,
        "fmu_files": inputs_provenance({}, fmu_dir)["fmus"],  # GUID and SHA-256 of every FMU used
        "stages": [{k: s[k] for k in ("name", "title", "status", "error", "wall_s", "log")}
                   | {"pid": s.get("pid"), "claims": len(s["verdicts"])} for s in stages],
    }
    write_json(out / "claims.json", {"mode": "quick" if quick else "full", "summary": counts,
                                     "claims": claims, "stages": record["stages"]})
    for entry, s in zip(record["stages"], stages):  # provenance: the base scenarios each stage used
        entry["scenarios"] = s.get("scenarios", [])
    write_json(out / "reproduce.json", record)
    atomic_write_text(out / "report.html", render(record, stages, out))
    return record


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover - not on every platform
        return None
