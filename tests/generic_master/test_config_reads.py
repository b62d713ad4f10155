"""Reading a bounded regular file (scenario and sweep files, carried files, summaries): its bytes
to the end whatever its size, the limit and the refusals as before, and no buffer of the limit's
size for a small file (every sweep point reads its scenario's files again)."""

from __future__ import annotations

import os
import tracemalloc

import pytest

import orchestrator.config as C
from orchestrator.config import read_regular_file
from orchestrator.errors import ConfigError


@pytest.mark.parametrize("size", [0, 1, 972, 65535, 65536, 65537, 200_001])
def test_a_file_is_read_to_its_end(tmp_path, size):
    data = os.urandom(size)
    (tmp_path / "f").write_bytes(data)
    assert read_regular_file(tmp_path / "f", 300_000) == data


def test_the_limit_holds_at_one_byte(tmp_path):
    (tmp_path / "f").write_bytes(b"x" * 1000)
    assert read_regular_file(tmp_path / "f", 1000) == b"x" * 1000
    with pytest.raises(ConfigError, match="larger than 999 bytes"):
        read_regular_file(tmp_path / "f", 999)


@pytest.mark.skipif(not os.path.isfile("/proc/self/status"), reason="no procfs here")
def test_a_regular_file_without_a_size_is_read_to_its_end(monkeypatch):
    """procfs reports a size of 0: reads of 16 bytes go on to the end (and the content is equal to
    the one a plain read gives, apart from the counters of this process that may change meanwhile)."""
    monkeypatch.setattr(C, "READ_CHUNK", 16)
    assert os.stat("/proc/self/status").st_size == 0
    got = read_regular_file("/proc/self/status", 1 << 20).decode()
    with open("/proc/self/status") as fh:
        want = fh.read()
    assert len(got) > 200 and got.splitlines()[:3] == want.splitlines()[:3]
    assert [line.split(":")[0] for line in got.splitlines()] == [line.split(":")[0] for line in want.splitlines()]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_unread(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(ConfigError, match="is not a regular file"):
        read_regular_file(tmp_path / "fifo", 1000)


def test_a_small_file_takes_no_buffer_of_the_limit(tmp_path):
    """A 1 kB file under a 4 MiB limit: the read allocates well under 1 MiB at its peak."""
    (tmp_path / "f").write_bytes(b"y" * 1024)
    tracemalloc.start()
    try:
        read_regular_file(tmp_path / "f", 4 * 1024 * 1024)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1024 * 1024


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="no symbolic links here")
def test_a_link_is_followed_unless_refused(tmp_path):
    (tmp_path / "f").write_bytes(b"data")
    (tmp_path / "link").symlink_to(tmp_path / "f")
    assert read_regular_file(tmp_path / "link", 100) == b"data"
    with pytest.raises(ConfigError, match=r"link: .*link is a symbolic link; give the file itself"):
        read_regular_file(tmp_path / "link", 100, key="link",
                          link_refusal=f"{tmp_path / 'link'} is a symbolic link; give the file itself")


@pytest.mark.skipif(not hasattr(os, "O_NOFOLLOW"), reason="no O_NOFOLLOW here")
def test_a_link_swapped_in_after_the_check_is_refused_by_the_open(tmp_path, monkeypatch):
    """The file is a regular one when checked and a link when opened: the open itself refuses it."""
    (tmp_path / "target").write_bytes(b"secret")
    path = tmp_path / "f"
    path.write_bytes(b"mine")
    real_lstat = os.lstat

    def lstat_then_swap(p, *args, **kwargs):
        st = real_lstat(p, *args, **kwargs)
        if os.fspath(p) == os.fspath(path):
            path.unlink()
            path.symlink_to(tmp_path / "target")
        return st

    monkeypatch.setattr(C.os, "lstat", lstat_then_swap)
    with pytest.raises(ConfigError, match="is a symbolic link; give the file itself"):
        read_regular_file(path, 100, key="carried", link_refusal=f"{path} is a symbolic link; give the file itself")
