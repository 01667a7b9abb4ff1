"""The command line's lighter imports (aerocover.lean): pyogrio without pandas and numba without SciPy's linear
algebra in a process of its own, the plain imports in a program that imports aerocover as a library."""

from __future__ import annotations

import subprocess
import sys

from tests.helpers import EXAMPLE

SCRIPT = f"""
import sys
import numpy as np
from aerocover import lean
{{setup}}
from aerocover.field import read_field
field = read_field({str(EXAMPLE)!r})
print(round(field.area_ha, 2), 'pandas' in sys.modules)
from aerocover.planners.improve import _walk
print(_walk(np.array([1, 2, -1]), 0, 2).tolist(), 'scipy.linalg' in sys.modules)
import pandas, scipy.linalg  # both still to be had
print(pandas.Series([1, 2]).sum(), scipy.linalg.norm([3.0, 4.0]))
"""


def _run(setup: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", SCRIPT.format(setup=setup)], capture_output=True, text=True, check=True)
    return done.stdout.splitlines()


def test_the_command_lines_process_reads_a_field_and_runs_kernels_without_pandas_nor_scipys_linear_algebra():
    # OR-Tools imports pandas itself: improve's import brings it, after the field was read without it
    assert _run("lean.own_process()") == ["0.78 False", "[0, 1, 2] False", "3 5.0"]


def test_a_library_user_gets_pyogrio_and_numba_as_they_import_themselves():
    assert _run("") == ["0.78 True", "[0, 1, 2] True", "3 5.0"]


def test_a_plan_that_needs_no_planner_imports_no_pandas(tmp_path):
    argv = ["aerocover", "plan", str(EXAMPLE), "--pattern", "lawnmower", "--grid-angle", "140", "--out", str(tmp_path / "o")]
    code = f"import sys; from aerocover.cli import main; sys.argv = {argv!r}; main(); print('pandas' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip().splitlines()[-1] == "False", done.stderr
