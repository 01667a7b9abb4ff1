"""Field files as GIS tools write them: every format through GDAL, national CRSs, several parcels, KML and GeoJSON quirks.

The files are written by pyogrio (GDAL) itself, in the projected systems the
registers use; what is read back is compared with the lon/lat boundary they
were made from, not with the reader's own output.
"""

import json
import zipfile

import numpy as np
import pyogrio.raw
import pyproj
import pytest
import shapely
from shapely.geometry import Polygon, box, mapping

from aerocover.cli import main
from aerocover.errors import InputError
from aerocover.field import read_field, read_raw

from tests.helpers import DATA

VINEYARD = DATA / "fr_vineyard_rpg2022_346.geojson"  # lon -0.29, western France


def _vineyard() -> Polygon:
    geo = json.loads(VINEYARD.read_text())
    g = shapely.geometry.shape(geo["features"][0]["geometry"] if "features" in geo else geo)
    return shapely.force_2d(g.geoms[0] if hasattr(g, "geoms") else g)


def _rect(lon, lat, w_m=220.0, h_m=140.0, hole=True) -> Polygon:
    """A w x h metre parcel with its south-west corner at lon, lat and a hole in the middle."""
    dlon = w_m / (111_320.0 * np.cos(np.radians(lat)))
    dlat = h_m / 110_900.0
    outer = box(lon, lat, lon + dlon, lat + dlat)
    if not hole:
        return outer
    inner = box(lon + 0.4 * dlon, lat + 0.4 * dlat, lon + 0.55 * dlon, lat + 0.6 * dlat)
    return Polygon(outer.exterior.coords, [inner.exterior.coords])


def _project(poly, crs):
    tr = pyproj.Transformer.from_crs(4326, crs, always_xy=True)
    return shapely.transform(poly, lambda xy: np.column_stack(tr.transform(xy[:, 0], xy[:, 1])))


def _write(path, polys, *, crs="EPSG:4326", driver=None, names=None, layer=None, append=False, **kw):
    geoms = np.array([shapely.to_wkb(p) for p in polys], dtype=object)
    names = [f"parcel {k + 1}" for k in range(len(polys))] if names is None else names
    fields = dict(field_data=[np.array(names, dtype=object)], fields=["name"]) if names else dict(field_data=[], fields=[])
    pyogrio.raw.write(str(path), geoms, **fields, geometry_type="Polygon", crs=crs, driver=driver, layer=layer,
                      append=append, **kw)
    return path


def _hectares(lonlat) -> float:
    """The geodesic area of a lon/lat polygon: the truth the planar areas are held to."""
    return abs(pyproj.Geod(ellps="WGS84").geometry_area_perimeter(shapely.orient_polygons(lonlat))[0]) / 10_000.0


def _same_boundary(field, lonlat, tol=1e-7):
    """The field read is the boundary written: same vertices (to ``tol`` degrees) and area."""
    got = shapely.normalize(shapely.orient_polygons(field.lonlat))
    want = shapely.normalize(shapely.orient_polygons(lonlat))
    a, b = shapely.get_coordinates(got), shapely.get_coordinates(want)
    assert a.shape == b.shape
    assert np.abs(a - b).max() < tol
    assert len(field.holes) == len(list(want.interiors))


# --------------------------------------------------------------------------
# every format GDAL writes, in a national CRS where the format has one


@pytest.mark.parametrize(
    "name, driver, crs",
    [
        ("parcel.gpkg", "GPKG", "EPSG:2154"),
        ("parcel.fgb", "FlatGeobuf", "EPSG:2154"),
        ("parcel.gdb", "OpenFileGDB", "EPSG:2154"),
        ("parcel.shp", "ESRI Shapefile", "EPSG:2154"),
        ("parcel.gml", "GML", "EPSG:2154"),
        ("parcel.geojson", "GeoJSON", "EPSG:4326"),
        ("parcel.kml", "KML", "EPSG:4326"),
    ],
)
def test_formats_written_by_gdal_read_back_to_the_boundary(tmp_path, name, driver, crs):
    lonlat = _rect(-0.295, 45.515)  # western France: negative longitude, in Lambert-93
    geom = lonlat if crs == "EPSG:4326" else _project(lonlat, crs)
    path = _write(tmp_path / name, [geom], crs=crs, driver=driver)
    f = read_field(path)
    _same_boundary(f, lonlat)
    assert f.name == "parcel 1"
    assert f.crs == crs and f.projection.epsg == 32630


def test_zipped_shapefile_and_zipped_geodatabase(tmp_path):
    lonlat = _rect(-0.295, 45.515)
    _write(tmp_path / "p.shp", [_project(lonlat, 2154)], crs="EPSG:2154", driver="ESRI Shapefile")
    with zipfile.ZipFile(tmp_path / "p.zip", "w") as z:
        for ext in ("shp", "shx", "dbf", "prj", "cpg"):
            if (tmp_path / f"p.{ext}").exists():
                z.write(tmp_path / f"p.{ext}", f"p.{ext}")
    _same_boundary(read_field(tmp_path / "p.zip"), lonlat)
    _write(tmp_path / "r.gdb", [_project(lonlat, 2154)], crs="EPSG:2154", driver="OpenFileGDB")
    with zipfile.ZipFile(tmp_path / "r.gdb.zip", "w") as z:
        for f in sorted((tmp_path / "r.gdb").iterdir()):
            z.write(f, f"r.gdb/{f.name}")
    g = read_field(tmp_path / "r.gdb.zip")
    _same_boundary(g, lonlat)
    assert g.format == "filegdb"


@pytest.mark.filterwarnings("ignore:'crs' was not provided")
def test_dxf_has_no_crs_so_metres_need_crs(tmp_path):
    lonlat = _rect(5.66, 51.97, hole=False)  # Wageningen, in RD New
    path = _write(tmp_path / "cad.dxf", [_project(lonlat, 28992)], crs=None, driver="DXF", names=[])
    with pytest.raises(InputError, match=r"no coordinate system .* give the system with --crs"):
        read_field(path)
    f = read_field(path, crs="EPSG:28992")
    _same_boundary(f, lonlat)
    assert f.format == "dxf" and f.crs == "EPSG:28992"


@pytest.mark.parametrize(
    "lon, lat, crs, zone",
    [
        (-0.295, 45.515, "EPSG:2154", 32630),  # Lambert-93 (France), west of Greenwich
        (5.66, 51.97, "EPSG:28992", 32631),  # RD New (Netherlands)
        (-121.62, 36.68, "EPSG:2227", 32610),  # NAD83 / California zone 3, in US survey feet
        (-93.65, 42.03, "EPSG:26915", 32615),  # NAD83 / UTM 15N (Iowa), another datum
    ],
)
def test_national_crs_in_a_geopackage_is_reprojected(tmp_path, lon, lat, crs, zone):
    lonlat = _rect(lon, lat)
    path = _write(tmp_path / "register.gpkg", [_project(lonlat, crs)], crs=crs, driver="GPKG")
    f = read_field(path)
    _same_boundary(f, lonlat, tol=2e-7 if crs == "EPSG:26915" else 1e-7)
    assert f.projection.epsg == zone
    assert f.area_ha == pytest.approx(_hectares(lonlat), rel=2e-3)  # UTM's scale, at most 1.001 near a zone edge


def test_a_crs_that_does_not_fit_the_numbers_is_refused(tmp_path):
    # UTM 31N metres labelled as Lambert-93 land in the Atlantic, far from France
    path = _write(tmp_path / "wrong.gpkg", [_project(_rect(3.8, 43.6), 32631)], crs="EPSG:2154", driver="GPKG")
    with pytest.raises(InputError, match="outside the area the system is made for .* right one"):
        read_field(path)


def test_the_real_vineyard_through_lambert93_and_back(tmp_path):
    lonlat = _vineyard()
    path = _write(tmp_path / "rpg.gpkg", [_project(lonlat, 2154)], crs="EPSG:2154", driver="GPKG")
    f = read_field(path)
    _same_boundary(f, lonlat)
    assert f.area_ha == pytest.approx(read_field(VINEYARD).area_ha, rel=1e-6)


# --------------------------------------------------------------------------
# several parcels, several layers


@pytest.fixture
def farm(tmp_path):
    """A GeoPackage of four parcels of a farm, in Lambert-93, and a second layer of buildings."""
    parcels = [_rect(-0.295 + 0.004 * k, 45.515, 150 + 30 * k, 100, hole=False) for k in range(4)]
    path = tmp_path / "farm.gpkg"
    _write(path, [_project(p, 2154) for p in parcels], crs="EPSG:2154", driver="GPKG",
           names=["Les Vignes", "Le Pré", "La Côte", "Le Bois"], layer="parcels")
    return path, parcels


def test_several_parcels_and_no_choice_is_refused_with_a_list(farm):
    path, parcels = farm
    with pytest.raises(InputError) as e:
        read_field(path)
    msg = str(e.value)
    assert "holds 4 parcels" in msg and "--feature N" in msg and "--where" in msg
    assert f"1 Les Vignes ({_hectares(parcels[0]):.2f} ha)" in msg and f"4 Le Bois ({_hectares(parcels[3]):.2f} ha)" in msg
    assert "\n" not in msg


def test_feature_and_where_pick_one_parcel(farm):
    path, parcels = farm
    f = read_field(path, feature=2)
    _same_boundary(f, parcels[1])
    assert f.name == "Le Pré" and f.feature == 2
    g = read_field(path, where="name = 'La Côte'")
    _same_boundary(g, parcels[2])
    assert g.name == "La Côte"
    with pytest.raises(InputError, match="--feature 5 does not exist; the layer holds 4 parcel"):
        read_field(path, feature=5)
    with pytest.raises(InputError, match="selects 2 parcels; pick one"):
        read_field(path, where="name LIKE 'Le %'")
    h = read_field(path, where="name LIKE 'Le %'", feature=2)  # the second of those the clause selects
    assert h.name == "Le Bois"
    with pytest.raises(InputError, match="not a clause GDAL accepts"):
        read_field(path, where="nme = 'x'")
    with pytest.raises(InputError, match="selects no polygon"):
        read_field(path, where="name = 'nowhere'")


def test_layers_of_a_geopackage(farm):
    path, parcels = farm
    _write(path, [_project(_rect(-0.29, 45.52, 30, 20, hole=False), 2154)], crs="EPSG:2154", driver="GPKG",
           names=["barn"], layer="buildings", append=True)
    with pytest.raises(InputError, match=r"2 layers hold polygons; pick one with --layer NAME: parcels \(4 polygon features\), buildings"):
        read_field(path, feature=1)
    assert read_field(path, layer="buildings").name == "barn"
    _same_boundary(read_field(path, layer="parcels", feature=4), parcels[3])
    with pytest.raises(InputError, match="no layer 'roads'; the layers are parcels, buildings"):
        read_field(path, layer="roads")


def test_exclusion_files_take_every_polygon(tmp_path):
    field = tmp_path / "f.geojson"
    field.write_text(json.dumps(mapping(_rect(3.8, 43.6, 300, 200, hole=False))))
    zones = [_rect(3.8005, 43.6003, 20, 20, hole=False), _rect(3.801, 43.6008, 20, 20, hole=False)]
    ex = _write(tmp_path / "pylons.gpkg", [_project(z, 2154) for z in zones], crs="EPSG:2154", driver="GPKG")
    f = read_field(field, exclude=[ex])
    assert len(f.holes) == 2 and f.excluded == 1


def test_cli_picks_a_parcel_as_a_person_types_it(farm, tmp_path, capsys):
    path, _ = farm
    out = tmp_path / "m"
    common = ["--out", str(out), "--planner", "construct", "--work", "0.5", "--format", "summary", "--json"]
    assert main(["plan", str(path), *common]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--feature N" in err and "Le Bois" in err
    assert not out.exists()
    assert main(["plan", str(path), "--where", "name = 'Le Pré'", *common]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["field"]["name"] == "Le Pré" and summary["field"]["crs"] == "EPSG:2154"
    assert main(["plan", str(path), "--feature", "0", *common]) == 2
    assert "0 is not a number from 1" in capsys.readouterr().err


# --------------------------------------------------------------------------
# KML as Google Earth writes it, GeoJSON as people have it

GOOGLE_EARTH = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2">
<Document>
\t<name>Farm.kml</name>
\t<Style id="s"><LineStyle><color>ff0000ff</color></LineStyle></Style>
\t<Folder>
\t\t<name>My fields</name>
\t\t<Placemark>
\t\t\t<name>North vineyard</name>
\t\t\t<styleUrl>#s</styleUrl>
\t\t\t<MultiGeometry>
\t\t\t\t<Point><coordinates>{px},{py},0</coordinates></Point>
\t\t\t\t<Polygon>
\t\t\t\t\t<tessellate>1</tessellate>
\t\t\t\t\t<outerBoundaryIs>
\t\t\t\t\t\t<LinearRing>
\t\t\t\t\t\t\t<coordinates>
\t\t\t\t\t\t\t\t{outer}
\t\t\t\t\t\t\t</coordinates>
\t\t\t\t\t\t</LinearRing>
\t\t\t\t\t</outerBoundaryIs>
\t\t\t\t\t<innerBoundaryIs><LinearRing><coordinates>{inner}</coordinates></LinearRing></innerBoundaryIs>
\t\t\t\t</Polygon>
\t\t\t</MultiGeometry>
\t\t</Placemark>
\t</Folder>
\t<Folder><name>Pins</name><Placemark><name>Take-off</name><Point><coordinates>{px},{py},0</coordinates></Point></Placemark></Folder>
</Document>
</kml>
"""


def _ge_coords(ring, per_line=2):
    pts = [f"{x:.10f},{y:.10f},{12.5 + k}" for k, (x, y) in enumerate(ring.coords)]
    return "\n\t\t\t\t\t\t\t\t".join(" ".join(pts[i:i + per_line]) for i in range(0, len(pts), per_line)) + " "


def test_kml_as_google_earth_writes_it(tmp_path):
    lonlat = _rect(174.77, -41.29)  # Wellington, New Zealand
    text = GOOGLE_EARTH.format(px=174.7701, py=-41.2899, outer=_ge_coords(lonlat.exterior), inner=_ge_coords(lonlat.interiors[0], 5))
    (tmp_path / "farm.kml").write_text(text)
    f = read_field(tmp_path / "farm.kml")
    _same_boundary(f, lonlat)
    assert f.name == "North vineyard" and f.format == "kml" and f.projection.epsg == 32760
    with zipfile.ZipFile(tmp_path / "farm.kmz", "w") as z:
        z.writestr("doc.kml", text)
    g = read_field(tmp_path / "farm.kmz")
    _same_boundary(g, lonlat)
    assert g.format == "kmz"


def test_geojson_3d_old_crs_member_and_clockwise(tmp_path):
    lonlat = _rect(-58.45, -34.60)  # Buenos Aires province
    utm = _project(lonlat, 32721)
    rings = [[[x, y, 31.0] for x, y in r.coords] for r in [utm.exterior, *utm.interiors]]
    rings[0] = rings[0][::-1]  # the outer ring clockwise, as RFC 7946 says it should not be
    doc = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32721"}},
           "features": [{"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": rings}}]}
    (tmp_path / "old.geojson").write_text(json.dumps(doc))
    f = read_field(tmp_path / "old.geojson")
    _same_boundary(f, lonlat)
    assert f.crs == "EPSG:32721" and f.notes == ()


def test_unclosed_ring_repeated_vertices_and_spike_are_cleaned_and_said(tmp_path, capsys):
    lonlat = _rect(18.42, -33.92, hole=False)  # Cape Town
    x0, y0, x1, y1 = lonlat.bounds
    xm = (x0 + x1) / 2
    ring = [[x0, y0], [xm, y0], [xm, y0], [x1, y0], [x1, y1],
            [xm, y1], [xm, y1 + 0.0004], [xm, y1],  # a zero-area spike north
            [x0, y1]]  # not closed
    p = tmp_path / "messy.geojson"
    p.write_text(json.dumps({"type": "Feature", "properties": {"name": "messy"}, "geometry": {"type": "Polygon", "coordinates": [ring]}}))
    f = read_field(p)
    # the spike's base vertex is left twice once the spike is gone: two repeats in all
    assert f.notes == ("closed an unclosed ring", "removed 2 repeated vertices", "removed 1 zero-area spike")
    assert f.lonlat.equals(lonlat)  # the same region: only the collinear vertices remain
    assert len(f.lonlat.exterior.coords) == 7
    out = tmp_path / "m"
    # the notes said in the summary: the lawnmower over the cleaned field, no planner needed
    assert main(["plan", str(p), "--out", str(out), "--pattern", "lawnmower", "--grid-angle", "0", "--format", "summary",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert any("zero-area spike" in w for w in summary["warnings"])
    assert any("unclosed ring" in w for w in summary["warnings"])


def test_not_a_gdal_file_is_one_line(tmp_path):
    (tmp_path / "f.gpkg").write_bytes(b"SQLite format 3\x00garbage")
    with pytest.raises(InputError, match=r"f.gpkg: not GeoPackage \("):
        read_field(tmp_path / "f.gpkg")
    (tmp_path / "notes.docx").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(InputError, match="not a vector file GDAL reads"):
        read_field(tmp_path / "notes.docx")


def test_raw_reader_reports_the_layer_and_format(farm):
    path, _ = farm
    raw = read_raw(path, feature=3)
    assert raw.layer == "parcels" and raw.format == "gpkg" and raw.feature == 3 and raw.crs == "EPSG:2154"
