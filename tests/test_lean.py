"""The command line's lighter imports (aerocover.lean): pyogrio without pandas in a process of its own, the plain
import in a program that imports aerocover as a library."""

from __future__ import annotations

import subprocess
import sys

from tests.helpers import EXAMPLE

READ = f"""
import sys
from aerocover import lean
{{setup}}
from aerocover.field import read_field
field = read_field({str(EXAMPLE)!r})
print(round(field.area_ha, 2), 'pandas' in sys.modules)
import pandas
print(pandas.Series([1, 2]).sum())
"""


def _run(setup: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", READ.format(setup=setup)], capture_output=True, text=True, check=True)
    return done.stdout.split()


def test_the_command_lines_process_reads_a_field_without_importing_pandas_which_it_may_import_later():
    assert _run("lean.own_process()") == ["0.78", "False", "3"]


def test_a_library_user_gets_pyogrio_as_it_imports_itself():
    assert _run("") == ["0.78", "True", "3"]


def test_a_plan_that_needs_no_planner_imports_no_pandas(tmp_path):
    argv = ["aerocover", "plan", str(EXAMPLE), "--pattern", "lawnmower", "--grid-angle", "140", "--out", str(tmp_path / "o")]
    code = f"import sys; from aerocover.cli import main; sys.argv = {argv!r}; main(); print('pandas' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip().splitlines()[-1] == "False", done.stderr


KERNEL = """
import sys
import numpy as np
from aerocover import lean
{setup}
from aerocover.planners.improve import _walk
print(_walk(np.array([1, 2, -1]), 0, 2).tolist(), 'scipy.linalg' in sys.modules)
import scipy.linalg
print(scipy.linalg.norm([3.0, 4.0]))
"""


def test_the_command_lines_kernels_run_without_scipys_linear_algebra_which_it_may_import_later():
    done = subprocess.run([sys.executable, "-c", KERNEL.format(setup="lean.own_process()")], capture_output=True,
                          text=True, check=True)
    assert done.stdout.split("\n")[:2] == ["[0, 1, 2] False", "5.0"]


def test_a_library_users_numba_keeps_scipys_blas():
    done = subprocess.run([sys.executable, "-c", KERNEL.format(setup="")], capture_output=True, text=True, check=True)
    assert done.stdout.split("\n")[:2] == ["[0, 1, 2] True", "5.0"]
