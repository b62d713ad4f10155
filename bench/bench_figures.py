"""The cost of the report's figures: every PNG of ``reproduce --quick`` saved with matplotlib's
``bbox_inches="tight"``, with the tight box computed at the saved resolution
(:func:`bogie_cosim.output.figures.tight_bbox`) on matplotlib's own canvas, and as the package saves it
(:func:`bogie_cosim.output.files.savefig`: that box, on a canvas whose renderers share the extents of
plain text, :mod:`bogie_cosim.output.text_extents`); same bytes checked, CPU time.

The stages run in this process (their sweeps on a worker, as in ``reproduce --workers 1``); each
figure is kept (pickled) as it is handed to savefig, then the three ways are timed on fresh copies,
alternating, medians of the repeats; each repeat saves the figures in the stages' order with the
table of text extents emptied at its start, as a stage process fills it. Also printed: per stage, the
CPU of this process, of its sweep workers and of its figures' saves (the tight box, the draw, the
PNG).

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

from bogie_cosim.output import text_extents
from bogie_cosim.output.figures import PNG_DPI, plot_setup, tight_bbox
from bogie_cosim.output.files import savefig
from bogie_cosim.reproduce.run_stages import StageTask, run_stage
from bogie_cosim.reproduce.stage import StageContext
from bogie_cosim.reproduce.stages import select


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_stages(out: Path, fmu_dir: Path, names: list[str]) -> list[tuple[str, bytes]]:
    """Run the stages into ``out``; the figures they save, pickled as the package's savefig gets them
    (before its canvas), as (stage, pickle). Prints each stage's CPU and that of its saves (the tight
    box, the draw and the PNG)."""
    import matplotlib.figure

    kept: list[tuple[str, bytes]] = []
    real_canvas, real_savefig = text_extents.SharedExtentsCanvas, matplotlib.figure.Figure.savefig
    spent = {"cpu": 0.0, "started": 0.0}
    current = {"stage": ""}

    class Keep(real_canvas):
        def __init__(self, figure):
            kept.append((current["stage"], pickle.dumps(figure)))
            spent["started"] = time.process_time()
            super().__init__(figure)

    def timed(fig, *args, **kwargs):
        try:
            return real_savefig(fig, *args, **kwargs)
        finally:
            spent["cpu"] += time.process_time() - spent["started"]

    text_extents.SharedExtentsCanvas, matplotlib.figure.Figure.savefig = Keep, timed
    try:
        print(f"{'stage':15s} {'own CPU':>8s} {'sweeps':>7s} {'saving':>8s}  figures")
        for name in names:
            current["stage"], spent["cpu"] = name, 0.0
            n0, c0, s0 = len(kept), _children_cpu(), time.process_time()
            record = run_stage(StageTask(StageContext(out, name, True, ROOT / "scenarios", fmu_dir)))
            print(f"{name:15s} {time.process_time() - s0:7.2f}s {_children_cpu() - c0:6.2f}s {spent['cpu']:7.2f}s  "
                  f"{len(kept) - n0}{'' if record['status'] == 'ok' else '  ' + str(record['error'])}", flush=True)
    finally:
        text_extents.SharedExtentsCanvas, matplotlib.figure.Figure.savefig = real_canvas, real_savefig
    return kept


WAYS = ("tight", "box", "package")


def _save(blob: bytes, way: str, folder: Path) -> tuple[float, bytes]:
    """CPU seconds and PNG bytes of one save of a fresh copy of the figure, the ``way`` of :data:`WAYS`."""
    plt = plot_setup()
    fig = pickle.loads(blob)
    c0 = time.process_time()
    if way == "package":
        path = savefig(fig, folder / "figure.png")
        spent = time.process_time() - c0
        return spent, path.read_bytes()
    buffer = io.BytesIO()
    box = tight_bbox(fig) if way == "box" else None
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
        folder = Path(tmp)
        _save(figures[0][1], "package", folder)  # fonts and caches loaded before the timing
        times: dict[str, list[list[float]]] = {way: [[] for _ in figures] for way in WAYS}
        equal, unequal = 0, []
        for r in range(args.repeat):
            text_extents.shared_extents().clear()  # as a stage process starts
            for k, (_, blob) in enumerate(figures):
                outputs = {}
                for way in (WAYS if (r + k) % 2 == 0 else WAYS[::-1]):
                    spent, outputs[way] = _save(blob, way, folder)
                    times[way][k].append(spent)
                if outputs["tight"] == outputs["box"] == outputs["package"]:
                    equal += 1
                else:
                    unequal.append(f"{figures[k][0]} #{k} (repeat {r}: "
                                   + ", ".join(w for w in WAYS[1:] if outputs[w] != outputs["tight"]) + " differ)")
    total = {way: sum(median(x) for x in times[way]) for way in WAYS}
    print(f"{len(figures)} figures, CPU: bbox_inches='tight' {total['tight']:.2f} s, the tight box at the saved "
          f"resolution {total['box']:.2f} s ({total['box'] / total['tight']:.2f}), the package's savefig "
          f"{total['package']:.2f} s ({total['package'] / total['tight']:.2f}; against the box alone "
          f"{total['package'] / total['box']:.2f}); PNG bytes equal in {equal} of {len(figures) * args.repeat}")
    for text in unequal:
        print(f"  not equal: {text}")
    print(load())


if __name__ == "__main__":
    main()
