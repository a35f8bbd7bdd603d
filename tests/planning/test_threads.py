"""One BLAS thread per planning process (planning/threads.py), checked in fresh processes
so that the test process's own BLAS is left as it was."""

import json
import os
import subprocess
import sys

import pytest

from muacp.planning.threads import THREAD_VARIABLES, user_chose_threads

PROBE = """
import json, numpy, threadpoolctl
from muacp.planning.threads import limit_blas_threads
done = limit_blas_threads()
counts = [i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]
print(json.dumps({"done": done, "counts": counts}))
"""


def _probe(**env: str) -> dict:
    clean = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run(
        [sys.executable, "-c", PROBE], env={**clean, **env}, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_user_choice_is_read_from_every_variable():
    assert not user_chose_threads({})
    assert not user_chose_threads({"OPENBLAS_NUM_THREADS": " "})
    for name in THREAD_VARIABLES:
        assert user_chose_threads({name: "4"})


def test_cap_puts_every_blas_library_at_one_thread():
    result = _probe()
    assert result["done"] is True
    assert result["counts"] and all(c == 1 for c in result["counts"])


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two CPUs to see a second thread")
def test_a_thread_count_chosen_in_the_environment_is_left_alone():
    result = _probe(OPENBLAS_NUM_THREADS="2")
    assert result["done"] is False
    assert result["counts"] and all(c == 2 for c in result["counts"])


def test_the_command_line_runs_with_one_blas_thread(tmp_path):
    script = (
        "import sys, threadpoolctl, muacp.cli as cli\n"
        "cli._cmd_scenarios = lambda: print(json.dumps("
        "[i['num_threads'] for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas']"
        ")) or 0\n"
        "import json\n"
        "sys.exit(cli.main(['scenarios']))\n"
    )
    clean = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", script], env=clean, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    counts = json.loads(out.stdout)
    assert counts and all(c == 1 for c in counts)
