"""A command's modules are imported with the cyclic garbage collector paused (none of the ~90
collections of about 40 000 long-lived objects on the way), and it is on again afterwards."""

from __future__ import annotations

import gc
import json
import subprocess
import sys

import pytest

from bogie_cosim.cli import commands

PROBE = """
import gc, json, sys
from bogie_cosim.cli.main import build_parser
seen = []
gc.callbacks.append(lambda phase, info: seen.append(info["generation"]) if phase == "start" else None)
if sys.argv[1] == "parser":
    build_parser(["sweep"])
else:  # the same modules imported plainly
    import bogie_cosim.cli.sweep
print(json.dumps({"collections": len(seen), "enabled": gc.isenabled(), "numpy": "numpy" in sys.modules}))
"""


def _probe(how: str) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, how], capture_output=True, text=True, check=True, timeout=120)
    return json.loads(done.stdout)


def test_importing_a_command_skips_the_collections_and_leaves_the_collector_on():
    parser, plain = _probe("parser"), _probe("plain")
    assert parser["numpy"] and plain["numpy"]  # the sweep command's modules were imported
    assert plain["collections"] >= 40  # what importing them costs with the collector on
    assert parser["collections"] <= plain["collections"] // 3 and parser["enabled"]


@pytest.mark.parametrize("before", [True, False])
def test_the_collector_is_as_before_after_an_import_that_failed(before):
    (gc.enable if before else gc.disable)()
    try:
        with pytest.raises(ZeroDivisionError), commands.collection_paused():
            assert not gc.isenabled()
            1 / 0  # noqa: B018 - an import that fails
        assert gc.isenabled() is before
    finally:
        gc.enable()
