"""The heartbeat goes to the stderr of the job that started it, also while a step redirects stderr.

reproduce runs a stage in its own process (--workers 1) with stdout/stderr redirected into the
stage's log: the heartbeat of the whole job must still reach the user's stderr, not that log.
"""

from __future__ import annotations

import contextlib
import io
import time

from bogie_cosim.output.progress import ProgressBar


def test_heartbeat_stays_on_the_stream_of_its_job(monkeypatch):
    monkeypatch.setenv("BOGIE_COSIM_HEARTBEAT_S", "0.05")
    users, stage_log = io.StringIO(), io.StringIO()
    monkeypatch.setattr("sys.stderr", users)
    bar = ProgressBar(3, "reproduce", unit="stage")
    with contextlib.redirect_stderr(stage_log):  # a stage run in this process
        time.sleep(0.4)
    bar.close()
    assert "reproduce: 0/3 stages" in users.getvalue()
    assert "reproduce:" not in stage_log.getvalue()
