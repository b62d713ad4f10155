"""The native runtime's twin of bogie_core.resource_files.resolve (resource.c): a relative track_file is the file
in the folder of the resource location the host passes (FMI 2.0: a file: URI, percent-encoded; FMI 3.0: the
path), and nowhere else: on linux64 and, under wine, by the win64 DLL."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

from bogie_core.irregularity import generated_track
from bogie_core.track import track_csv_text

RUN = {"stop_time": 0.2, "output_interval": 0.01, "output": ["y", "y_track", "H"],
       "start_values": {"x": 1.25, "y0": 0.001, "v": 55.0}}


@pytest.fixture(scope="module")
def wheelrail3(tmp_path_factory) -> Path:
    """The native WheelRail as an FMI 3.0 FMU (linux64 only): its host passes the resource path itself."""
    from bogie_native.pack import build_native_fmu

    return build_native_fmu("WheelRail", tmp_path_factory.mktemp("native3"), win64=False, fmi=3)


def _extract(fmu: Path, tmp_path: Path) -> Path:
    """``fmu`` extracted into a folder whose URI needs percent-encoding, with a track in
    resources/files/track.csv."""
    folder = tmp_path / "un zipped 100%"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(folder)
    track = generated_track("DB-high", 1, 100.0, 1.0, 80.0, 10.0)
    (folder / "resources" / "files").mkdir(parents=True, exist_ok=True)
    (folder / "resources" / "files" / "track.csv").write_text(track_csv_text(track.s, track.y, track.wavelength_min))
    return folder


@pytest.fixture
def unzipped(native_dir, tmp_path) -> Path:
    return _extract(native_dir / "WheelRail.fmu", tmp_path)


def _run(folder: Path, track_file: str, **kw):
    return simulate_fmu(str(folder), **{**RUN, "start_values": {**RUN["start_values"], "track_file": track_file}},
                        **kw)


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_relative_track_file_is_read_from_the_resources_folder(fmi, native_dir, tmp_path, request):
    unzipped = _extract(native_dir / "WheelRail.fmu" if fmi == 2 else request.getfixturevalue("wheelrail3"), tmp_path)
    absolute = _run(unzipped, str(unzipped / "resources" / "files" / "track.csv"))
    relative = _run(unzipped, "files/track.csv")
    assert np.abs(absolute["y_track"]).max() > 1e-4
    for name in RUN["output"]:
        assert np.array_equal(relative[name], absolute[name]), name


@pytest.mark.parametrize("value,why", [("files/../files/track.csv", "'..'"), ("files\\track.csv", "'\\'"),
                                       ("outside.csv", "leaves it through a link")])
def test_a_reference_that_leaves_the_resources_folder_is_refused(unzipped, tmp_path, value, why):
    (tmp_path / "secret.csv").write_text("0,0\n1,0\n2,0\n3,0\n")
    (unzipped / "resources" / "outside.csv").symlink_to(tmp_path / "secret.csv")
    log: list[str] = []
    with pytest.raises(FMICallException):
        _run(unzipped, value, logger=lambda *args: log.append(args[-1].decode()), debug_logging=True)
    refusal = [m for m in log if "track_file" in m]
    assert refusal and f"track_file = '{value}'" in refusal[0] and why in refusal[0], log


# -- the win64 DLL under wine, through the plain C host -----------------------------------------------------------
@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> tuple[Path, Path]:
    """(the plain C host for linux64, its win64 build), or skip without a compiler, mingw-w64 or wine."""
    from tests.fmu.hosts import HostUnavailable, build_c_host
    from tests.native.test_platforms import HEADERS, HOST, wait_for_wine, win_exe

    folder = tmp_path_factory.mktemp("hosts")
    try:
        linux = build_c_host(folder)
    except HostUnavailable as e:
        pytest.skip(str(e))
    yield linux, win_exe(HOST, HEADERS, folder / "host.exe")
    wait_for_wine()


def _host_run(host: Path, folder: Path, binary: str, track_file: str) -> subprocess.CompletedProcess:
    """The C host on the extracted WheelRail in ``folder`` (cwd), resources passed as the folder's file: URI."""
    from tests.native.test_platforms import CLEAN_ENV, WINE

    md = read_model_description(str(folder))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    values = {**RUN["start_values"], "x": 1.25}
    args = [binary, "resources", md.guid, "0.01", "20", *[a for name, value in values.items()
                                                         for a in ("-r", f"{vr[name]}={value!r}")],
            "-s", f"{vr['track_file']}={track_file}", *[a for name in RUN["output"] for a in ("-o", str(vr[name]))]]
    env = {**CLEAN_ENV, "FMI_HOST_LOG": "1"}
    if host.suffix == ".exe":
        args, env = [WINE, str(host), *args], {**env, "WINEDEBUG": "-all", "HOME": str(Path.home())}
    else:
        args = [str(host), *args]
    return subprocess.run(args, capture_output=True, text=True, cwd=folder, env=env, timeout=300)


def test_the_win64_dll_reads_a_relative_track_file_as_linux64_does(hosts, unzipped):
    linux = _host_run(hosts[0], unzipped, "binaries/linux64/WheelRail.so", "files/track.csv")
    win = _host_run(hosts[1], unzipped, "binaries/win64/WheelRail.dll", "files/track.csv")
    assert linux.returncode == 0 and win.returncode == 0, linux.stderr[-800:] + win.stderr[-800:]
    rows = [np.array([[float(x) for x in line.split(",")] for line in p.stdout.splitlines()[1:]]) for p in (linux, win)]
    assert np.abs(rows[0][:, 2]).max() > 1e-5  # y_track: the file was read
    np.testing.assert_allclose(rows[1], rows[0], rtol=0, atol=1e-12 * np.abs(rows[0]).max())


@pytest.mark.parametrize("platform", ["linux64", "win64"])
def test_a_link_out_of_the_resources_folder_is_refused_on_both_platforms(hosts, unzipped, tmp_path, platform):
    (tmp_path / "secret.csv").write_text("0,0\n1,0.01\n2,0\n3,0.01\n")
    (unzipped / "resources" / "outside.csv").symlink_to(tmp_path / "secret.csv")
    host, binary = (hosts[0], "binaries/linux64/WheelRail.so") if platform == "linux64" else \
        (hosts[1], "binaries/win64/WheelRail.dll")
    proc = _host_run(host, unzipped, binary, "outside.csv")
    assert proc.returncode == 4, proc.stdout[-400:] + proc.stderr[-800:]
    assert "track_file = 'outside.csv': expected a file inside the FMU's resources folder (this one leaves it " \
           "through a link)" in proc.stderr
