"""The package's own names: what ``import aerocover`` offers, and the README's example run as written."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

import aerocover
from tests.helpers import EXAMPLE, ROOT


def test_every_public_name_loads_and_dir_lists_it():
    assert {"plan_field", "PlanOptions", "FieldPlan", "read_field", "write_outputs", "summary_text",
            "plan_fleet_field", "Vehicle", "Camera", "presets"} <= set(aerocover.__all__)
    assert set(aerocover.__all__) <= set(dir(aerocover))
    for name in aerocover.__all__:
        assert getattr(aerocover, name) is not None, name


def test_importing_the_package_loads_nothing_heavy():
    code = "import sys, aerocover; print(sorted(m for m in ('numpy', 'shapely', 'ortools', 'numba', 'matplotlib') if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_the_readmes_example_plans_a_parcel_of_a_geopackage(tmp_path, monkeypatch):
    import numpy as np
    import pyogrio
    from pyogrio.raw import read, write

    meta, _, geometry, _ = read(str(EXAMPLE))
    write(str(tmp_path / "parcels.gpkg"), geometry, [np.array(["B7"] * len(geometry), dtype=object)], ["code"],
          geometry_type=meta["geometry_type"], crs=meta["crs"], driver="GPKG")
    assert pyogrio.read_info(str(tmp_path / "parcels.gpkg"))["features"] == 1
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Python API.*?```python\n(.*?)```", readme, re.S).group(1)
    assert "parcels.gpkg" in block and len(block.strip().splitlines()) <= 7
    monkeypatch.chdir(tmp_path)
    # the example as written, with a small budget so that the test is quick
    code = block.replace("side_overlap=70)", "side_overlap=70, work=0.3)")
    assert code != block
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "out" / "b7" / "mission.plan").is_file()
    assert (tmp_path / "out" / "b7" / "summary.json").is_file()


def test_one_vehicle_plans_as_its_take_off_landing_speed_and_endurance():
    kw = dict(altitude_m=80, planner="construct", work=0.3, grid_angle=0.0, pattern="lawnmower")
    vehicle = aerocover.Vehicle(takeoff=(3.19680, 43.38079), landing=(3.19636, 43.38180), speed=4.0, endurance_s=600.0)
    by_vehicle = aerocover.plan_field(EXAMPLE, vehicle=vehicle, **kw)
    by_words = aerocover.plan_field(EXAMPLE, takeoff=(3.19680, 43.38079), landing=(3.19636, 43.38180), speed=4.0,
                                    endurance_min=10.0, **kw)
    assert by_vehicle.summary()["mission"] == by_words.summary()["mission"]
    assert by_vehicle.waypoints.xy.tolist() == by_words.waypoints.xy.tolist()
    with pytest.raises(aerocover.InputError, match="not both"):
        aerocover.plan_field(EXAMPLE, vehicle=vehicle, takeoff=(3.19680, 43.38079), **kw)
