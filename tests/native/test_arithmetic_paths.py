"""The native runtime's fast arithmetic gives the bits of its plain loops.

The step matrix product runs four rows at a time (AVX or SSE2, or the same order in plain C without them) and
the sub-steps' port shift sums only its non-zero columns, and the matrix products of the step
matrices (``bn_matmul``) sum eight or two columns at once (SSE2); all keep every sum's terms and
order, so a build with ``BN_REFERENCE_ARITHMETIC`` (one row at a time, every column), ``BN_NO_SSE2`` or
``BN_NO_AVX`` (the product in SSE2 registers where the shipped build takes AVX's on a processor that
has them) must write the same results.csv bytes as the shipped build, over a coupled run of the paper bogie
(sub-stepped wheelsets, derivative chains, inputs that change every step), also with a speed ramp
(new step matrices at every step).
"""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import pytest

from bogie_cosim.scenario import load_scenario
from bogie_native.pack import compile_binary
from orchestrator.execution import Simulation
from orchestrator.observers import CsvRecorder

ROOT = Path(__file__).resolve().parents[2]


def _rebuilt(native_dir: Path, out: Path, define: str) -> Path:
    """The FMUs of ``native_dir`` with their linux64 binaries compiled from their own sources with ``define``."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    out.mkdir()
    for fmu in sorted(native_dir.glob("*.fmu")):
        name, root = fmu.stem, out / fmu.stem
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(root)
        compile_binary(root / "sources", name, root / "binaries" / "linux64" / f"{name}.so", cc, defines=(define,))
        with zipfile.ZipFile(out / fmu.name, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(root).as_posix())
    return out


#: a speed ramp through the flange's range: new step matrices (matrix exponentials, their products) at every step
RAMP = "speed = {from_kmh = 320.0, to_kmh = 120.0, start_s = 0.1, duration_s = 0.8}"


def _csv(fmu_dir: Path, path: Path, ramp: bool = False) -> bytes:
    changes = ["simulation.stop=1.0", "output.interval=0.005"]
    if ramp:
        changes += [RAMP, "instances.wheelset_front.parameters.y0 = 0.006"]
    sc = load_scenario(ROOT / "scenarios" / "paper_bogie.toml", changes, fmu_dir=fmu_dir)
    with Simulation(sc.system) as sim:
        sim.run([CsvRecorder(path)])
    return path.read_bytes()


@pytest.mark.parametrize("ramp", [False, True])
@pytest.mark.parametrize("define", ["BN_REFERENCE_ARITHMETIC", "BN_NO_SSE2", "BN_NO_AVX"])
def test_fast_paths_write_the_bits_of_the_plain_loops(native_dir, tmp_path, define, ramp):
    shipped = _csv(native_dir, tmp_path / "shipped.csv", ramp)
    plain = _csv(_rebuilt(native_dir, tmp_path / "plain", define), tmp_path / "plain.csv", ramp)
    rows = shipped.decode().splitlines()
    assert len(rows) == 202 and len(set(rows[1:])) == 201  # 1 s at 5 ms: the signals move at every step
    assert plain == shipped
