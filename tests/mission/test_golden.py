"""The mission files of a handful of plans are byte for byte the golden ones (tests/golden/make_golden.py)."""

from __future__ import annotations

import pytest

pytest.importorskip("rasterio", reason="the terrain case writes a DEM")

from tests.golden import make_golden as golden  # noqa: E402 - after the skip


@pytest.mark.parametrize("name", list(golden.CASES))
def test_the_files_are_the_golden_ones(tmp_path, name):
    made = golden.mission_files(golden.plan_case(name, tmp_path / name, tmp_path))
    kept = {p.relative_to(golden.GOLDEN / name).as_posix(): p.read_bytes()
            for p in sorted((golden.GOLDEN / name).rglob("*")) if p.is_file()}
    assert sorted(made) == sorted(kept)
    for rel, data in kept.items():
        assert made[rel] == data, f"{name}/{rel} differs from tests/data/golden (python tests/golden/make_golden.py {name})"
