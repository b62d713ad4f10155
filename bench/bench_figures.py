"""The cost of the report's figures: every PNG of ``reproduce --quick`` saved with matplotlib's
``bbox_inches="tight"`` and as the package saves it (its tight box computed at the saved resolution,
:func:`bogie_cosim.output.figures.tight_bbox`), same bytes checked, CPU time.

The stages run in this process (their sweeps on a worker, as in ``reproduce --workers 1``); each
figure is kept (pickled) as it is handed to savefig, then both ways are timed on fresh copies,
alternating, medians of the repeats. Also printed: per stage, the CPU of this process, of its sweep
workers and of its savefig calls.

    .venv/bin/python bench/bench_figures.py [--fmu-dir fmus/native] [--stages fig2 s4-h] [--repeat 5]
"""

from __future__ import annotations

import argparse
import io
import pickle
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import ROOT, load, median

from bogie_cosim.output.figures import PNG_DPI, plot_setup, tight_bbox
from bogie_cosim.reproduce.run_stages import StageTask, run_stage
from bogie_cosim.reproduce.stage import StageContext
from bogie_cosim.reproduce.stages import select


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_stages(out: Path, fmu_dir: Path, names: list[str]) -> list[tuple[str, bytes]]:
    """Run the stages into ``out``; the figures they save, pickled, as (stage, pickle)."""
    import matplotlib.figure

    kept: list[tuple[str, bytes]] = []
    real = matplotlib.figure.Figure.savefig
    spent = {"cpu": 0.0}
    current = {"stage": ""}

    def keep(fig, *args, **kwargs):
        kept.append((current["stage"], pickle.dumps(fig)))
        c0 = time.process_time()
        try:
            return real(fig, *args, **kwargs)
        finally:
            spent["cpu"] += time.process_time() - c0

    matplotlib.figure.Figure.savefig = keep
    try:
        print(f"{'stage':15s} {'own CPU':>8s} {'sweeps':>7s} {'savefig':>8s}  figures")
        for name in names:
            current["stage"], spent["cpu"] = name, 0.0
            n0, c0, s0 = len(kept), _children_cpu(), time.process_time()
            record = run_stage(StageTask(StageContext(out, name, True, ROOT / "scenarios", fmu_dir)))
            print(f"{name:15s} {time.process_time() - s0:7.2f}s {_children_cpu() - c0:6.2f}s {spent['cpu']:7.2f}s  "
                  f"{len(kept) - n0}{'' if record['status'] == 'ok' else '  ' + str(record['error'])}", flush=True)
    finally:
        matplotlib.figure.Figure.savefig = real
    return kept


def _save(blob: bytes, package: bool) -> tuple[float, bytes]:
    """CPU seconds and PNG bytes of one save of a fresh copy of the figure."""
    plt = plot_setup()
    fig = pickle.loads(blob)
    buffer = io.BytesIO()
    c0 = time.process_time()
    box = tight_bbox(fig) if package else None
    fig.savefig(buffer, format="png", dpi=PNG_DPI, bbox_inches="tight" if box is None else box)
    spent = time.process_time() - c0
    plt.close(fig)
    return spent, buffer.getvalue()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus" / "native")
    ap.add_argument("--stages", nargs="*", default=None)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(load())
    with tempfile.TemporaryDirectory() as tmp:
        figures = run_stages(Path(tmp), args.fmu_dir.resolve(), select(args.stages, True))
    _save(figures[0][1], True)  # fonts and caches loaded before the timing
    times: dict[str, list[list[float]]] = {"tight": [], "package": []}
    equal = 0
    for _, blob in figures:
        per = {"tight": [], "package": []}
        outputs = {}
        for r in range(args.repeat):
            for way in (("tight", "package") if r % 2 == 0 else ("package", "tight")):
                spent, outputs[way] = _save(blob, way == "package")
                per[way].append(spent)
        equal += outputs["tight"] == outputs["package"]
        for way in per:
            times[way].append(per[way])
    tight = sum(median(x) for x in times["tight"])
    package = sum(median(x) for x in times["package"])
    print(f"{len(figures)} figures: bbox_inches='tight' {tight:.2f} s CPU, the package's savefig {package:.2f} s "
          f"= {package / tight:.2f}; PNG bytes equal in {equal} of {len(figures)}")
    print(load())


if __name__ == "__main__":
    main()
