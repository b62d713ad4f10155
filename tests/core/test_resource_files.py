"""Where a unit finds the file of a file parameter (bogie_core.resource_files.resolve): an absolute path as
given, a relative one inside the FMU's resources folder and nowhere else; special files refused."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from bogie_core.errors import ParameterError
from bogie_core.resource_files import resolve


@pytest.fixture
def resources(tmp_path) -> Path:
    folder = tmp_path / "unzipped" / "resources"
    (folder / "files").mkdir(parents=True)
    (folder / "files" / "track.csv").write_text("0,0\n")
    return folder


def test_names_and_absolute_paths_are_taken_as_given(resources, tmp_path):
    outside = tmp_path / "track.csv"
    outside.write_text("0,0\n")
    assert resolve("track_file", str(outside), str(resources)) == str(outside)
    assert resolve("track_file", "", str(resources)) == ""
    assert resolve("wheel_profile", "s1002", str(resources)) == "s1002"  # a built-in profile, any case
    assert resolve("rail_profile", "60E1", None) == "60E1"
    assert resolve("gauge_m", "files/../x", None) == "files/../x"  # not a file parameter


def test_a_relative_path_is_the_file_in_the_resources_folder(resources):
    assert resolve("track_file", "files/track.csv", str(resources)) == str(resources / "files" / "track.csv")
    assert resolve("contact_table", "files/none.csv", str(resources)) == str(resources / "files" / "none.csv")


@pytest.mark.parametrize("value,why", [("files/../../track.csv", "'..'"), ("../track.csv", "'..'"),
                                       ("files\\track.csv", "'\\'"), ("C:track.csv", "':'")])
def test_a_reference_that_could_leave_the_folder_is_refused(resources, value, why):
    with pytest.raises(ParameterError) as e:
        resolve("track_file", value, str(resources))
    assert str(e.value).startswith(f"track_file = {value!r}: ") and why in str(e.value)


def test_a_reference_that_leaves_the_folder_through_a_link_is_refused(resources, tmp_path):
    (tmp_path / "secret.csv").write_text("0,0\n")
    (resources / "files" / "inside.csv").symlink_to(resources / "files" / "track.csv")
    (resources / "files" / "outside.csv").symlink_to(tmp_path / "secret.csv")
    assert resolve("track_file", "files/inside.csv", str(resources)) == str(resources / "files" / "track.csv")
    with pytest.raises(ParameterError, match="leaves it through a link"):
        resolve("track_file", "files/outside.csv", str(resources))


def test_a_reference_without_a_resources_folder_is_refused():
    with pytest.raises(ParameterError, match=r"^wheel_profile = 'files/w.csv': expected an absolute path"):
        resolve("wheel_profile", "files/w.csv", None)


@pytest.mark.parametrize("special", ["fifo", "/dev/zero", "directory"])
def test_a_special_file_is_refused_before_it_is_read(tmp_path, special):
    path = {"fifo": tmp_path / "fifo.csv", "/dev/zero": Path("/dev/zero"), "directory": tmp_path}[special]
    if special == "fifo":
        os.mkfifo(path)
    with pytest.raises(ParameterError, match="not a regular file"):
        resolve("wheel_profile", str(path), None)
