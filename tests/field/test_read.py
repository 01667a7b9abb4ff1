"""Reading field boundaries (GeoJSON, KML, KMZ, shapefile, WKT), validation, UTM."""

import json
import zipfile

import numpy as np
import pytest
import pyogrio.raw
import shapely
from shapely.geometry import MultiPolygon, Polygon, box, mapping

from aerocover.errors import InputError
from aerocover.field import from_geometry, read_field, read_raw, utm_for, utm_zone

from tests.helpers import EXAMPLE, HOLES

# a 200 m x 100 m field near Montpellier, with one 40 m x 20 m hole
LON0, LAT0 = 3.8, 43.6
DLON, DLAT = 200 / 80_900, 100 / 111_100


def _field_polygon(hole=True):
    outer = [(LON0, LAT0), (LON0 + DLON, LAT0), (LON0 + DLON, LAT0 + DLAT), (LON0, LAT0 + DLAT), (LON0, LAT0)]
    holes = []
    if hole:
        h = box(LON0 + 0.4 * DLON, LAT0 + 0.4 * DLAT, LON0 + 0.6 * DLON, LAT0 + 0.6 * DLAT)
        holes = [list(h.exterior.coords)[::-1]]
    return Polygon(outer, holes)


def _write_kml(path, poly, extra_hole=None):
    def coords(ring):
        return " ".join(f"{x:.8f},{y:.8f},0" for x, y in ring.coords)

    inner = "".join(
        f"<innerBoundaryIs><LinearRing><coordinates>{coords(r)}</coordinates></LinearRing></innerBoundaryIs>"
        for r in list(poly.interiors) + ([extra_hole.exterior] if extra_hole is not None else [])
    )
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
        "<name>kml field</name><Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>"
        f"{coords(poly.exterior)}</coordinates></LinearRing></outerBoundaryIs>{inner}</Polygon></Placemark></Document></kml>"
    )


def _write_shp(base, poly, crs="EPSG:4326"):
    pyogrio.raw.write(f"{base}.shp", np.array([shapely.to_wkb(poly)], dtype=object), [np.array(["shp field"], dtype=object)],
                      fields=["name"], geometry_type="Polygon", crs=crs, driver="ESRI Shapefile")


def test_geojson_example_field():
    f = read_field(EXAMPLE)
    assert f.name == "fr_vineyard_rpg2022_846"
    assert f.projection.epsg == 32631
    assert f.area_ha == pytest.approx(0.782, abs=0.001)  # the area its properties state
    assert "IGN" in f.properties["license"]


def test_geojson_with_holes():
    f = read_field(HOLES)
    assert len(f.holes) == 3
    assert f.projection.epsg == 32634
    assert f.area_ha == pytest.approx(1.963, abs=0.001)


@pytest.mark.parametrize("kind", ["Polygon", "MultiPolygon", "Feature", "FeatureCollection"])
def test_geojson_kinds(tmp_path, kind):
    poly = _field_polygon()
    geom = mapping(poly)
    data = {
        "Polygon": geom,
        "MultiPolygon": mapping(MultiPolygon([poly])),
        "Feature": {"type": "Feature", "properties": {"name": "f"}, "geometry": geom},
        "FeatureCollection": {"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [LON0, LAT0]}},
            {"type": "Feature", "properties": {"name": "f"}, "geometry": geom}]},
    }[kind]
    p = tmp_path / "f.geojson"
    p.write_text(json.dumps(data))
    f = read_field(p)
    assert f.area_m2 == pytest.approx(200 * 100 - 40 * 20, rel=0.01)
    assert len(f.holes) == 1


def test_altitudes_in_coordinates_are_dropped(tmp_path):
    poly = shapely.force_3d(_field_polygon(), 120.0)
    p = tmp_path / "z.geojson"
    p.write_text(json.dumps(mapping(poly)))
    f = read_field(p)
    assert not f.lonlat.has_z and not f.utm.has_z
    assert f.area_m2 == pytest.approx(200 * 100 - 40 * 20, rel=0.01)


def test_kml_holes_each_their_own_boundary(tmp_path):
    poly = _field_polygon()
    second = box(LON0 + 0.1 * DLON, LAT0 + 0.1 * DLAT, LON0 + 0.2 * DLON, LAT0 + 0.2 * DLAT)
    p = tmp_path / "f.kml"
    _write_kml(p, poly, second)
    f = read_field(p)
    assert f.name == "kml field" and f.format == "kml"
    assert len(f.holes) == 2


def test_kmz(tmp_path):
    kml = tmp_path / "doc.kml"
    _write_kml(kml, _field_polygon())
    p = tmp_path / "f.kmz"
    with zipfile.ZipFile(p, "w") as z:
        z.write(kml, "doc.kml")
    assert len(read_field(p).holes) == 1


def test_shapefile_and_zipped(tmp_path):
    poly = _field_polygon()
    _write_shp(tmp_path / "field", poly)
    f = read_field(tmp_path / "field.shp")
    assert f.name == "shp field" and len(f.holes) == 1
    assert f.area_m2 == pytest.approx(200 * 100 - 40 * 20, rel=0.01)
    z = tmp_path / "field.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for ext in ("shp", "shx", "dbf", "prj"):
            zf.write(tmp_path / f"field.{ext}", f"field.{ext}")
    g = read_field(z)
    assert g.area_m2 == pytest.approx(f.area_m2)


def test_shapefile_in_another_crs_is_reprojected(tmp_path):
    import pyproj

    poly = _field_polygon(hole=False)
    tr = pyproj.Transformer.from_crs(4326, 2154, always_xy=True)
    lambert = shapely.transform(poly, lambda xy: np.column_stack(tr.transform(xy[:, 0], xy[:, 1])))
    _write_shp(tmp_path / "l93", lambert, crs="EPSG:2154")
    f = read_field(tmp_path / "l93.shp")
    assert f.lonlat.bounds == pytest.approx(poly.bounds, abs=1e-7)


def test_wkt(tmp_path):
    p = tmp_path / "f.wkt"
    p.write_text(_field_polygon().wkt)
    assert len(read_field(p).holes) == 1


def test_exclude_adds_holes(tmp_path):
    p = tmp_path / "f.geojson"
    p.write_text(json.dumps(mapping(_field_polygon(hole=False))))
    ex = tmp_path / "pylon.wkt"
    ex.write_text(box(LON0 + 0.7 * DLON, LAT0 + 0.3 * DLAT, LON0 + 0.8 * DLON, LAT0 + 0.5 * DLAT).wkt)
    f = read_field(p, exclude=[ex])
    assert len(f.holes) == 1 and f.excluded == 1
    assert f.area_m2 == pytest.approx(200 * 100 - 20 * 20, rel=0.01)


# --------------------------------------------------------------------------
# bad input: one line, the reason


def _gj(tmp_path, coords, name="bad.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps({"type": "Polygon", "coordinates": [coords]}))
    return p


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_field(tmp_path / "nope.geojson")


@pytest.mark.parametrize(
    "text, match",
    [
        ('{"type": "Point", "coordinates": [3.8, 43.6]}', "no polygon"),
        ("{not json", "not GeoJSON"),
        ('{"a": 1}', "not GeoJSON"),
    ],
)
def test_not_a_field(tmp_path, text, match):
    p = tmp_path / "x.geojson"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_field(p)


def test_not_wkt_or_kml(tmp_path):
    (tmp_path / "a.wkt").write_text("LINESTRING (0 0, 1 1)")
    with pytest.raises(InputError, match="not a POLYGON"):
        read_field(tmp_path / "a.wkt")
    (tmp_path / "b.kml").write_text("<kml><Document></Document>")
    with pytest.raises(InputError, match="not KML"):
        read_field(tmp_path / "b.kml")
    (tmp_path / "c.shp").write_bytes(b"garbage")
    with pytest.raises(InputError, match="shapefile"):
        read_field(tmp_path / "c.shp")


def test_self_intersection_says_where_and_repair(tmp_path):
    # a bow tie: the ring crosses itself in the middle
    bow = [[LON0, LAT0], [LON0 + DLON, LAT0 + DLAT], [LON0 + DLON, LAT0], [LON0, LAT0 + DLAT], [LON0, LAT0]]
    p = _gj(tmp_path, bow)
    with pytest.raises(InputError) as e:
        read_field(p)
    msg = str(e.value)
    assert "self-intersection at lon 3.80123" in msg and "repair=True applies" in msg and "\n" not in msg
    from aerocover.errors import said
    from aerocover.options import FLAGS

    assert said(e.value, FLAGS).endswith("; --repair applies make_valid")  # as the command line says it
    f = read_field(p, repair=True)
    assert f.repaired and f.utm.is_valid and f.area_m2 > 0


def test_coordinates_out_of_range_and_swapped(tmp_path):
    swapped = [[LAT0, LON0 + 90], [LAT0 + 0.001, LON0 + 90], [LAT0 + 0.001, LON0 + 90.001], [LAT0, LON0 + 90]]
    with pytest.raises(InputError, match="swapped"):
        read_field(_gj(tmp_path, swapped))
    projected = [[770000, 4830000], [770200, 4830000], [770200, 4830100], [770000, 4830000]]
    with pytest.raises(InputError, match="projected metres"):
        read_field(_gj(tmp_path, projected))


def test_spans_continents(tmp_path):
    # one point's lat/lon swapped: the "field" spans from France to the Indian Ocean
    coords = [[LON0, LAT0], [LON0 + DLON, LAT0], [LAT0, LON0], [LON0, LAT0]]
    with pytest.raises(InputError, match="spans"):
        read_field(_gj(tmp_path, coords))


def test_null_island(tmp_path):
    coords = [[0.0, 0.0], [0.002, 0.0], [0.002, 0.001], [0.0, 0.0]]
    with pytest.raises(InputError, match="Gulf of Guinea"):
        read_field(_gj(tmp_path, coords))


def test_directory_is_not_a_field(tmp_path):
    with pytest.raises(InputError, match="directory"):
        read_field(tmp_path)


# --------------------------------------------------------------------------
# projection


def test_utm_zone_rules():
    assert utm_zone(3.18, 43.29) == 31
    assert utm_zone(-0.3, 45.5) == 30
    assert utm_zone(5.0, 60.0) == 32  # Norway exception
    assert utm_zone(10.0, 78.0) == 33  # Svalbard exception
    assert utm_for(-58.4, -34.6).epsg == 32721  # southern hemisphere


def test_projection_round_trip_and_area():
    f = read_field(HOLES)
    back = f.projection.to_lonlat(f.utm)
    assert shapely.get_coordinates(back) == pytest.approx(shapely.get_coordinates(f.lonlat), abs=1e-9)
    # the geodesic area agrees with the UTM area to a fraction of a percent
    import pyproj

    geod_area = abs(pyproj.Geod(ellps="WGS84").geometry_area_perimeter(f.lonlat)[0])
    assert f.area_m2 == pytest.approx(geod_area, rel=2e-3)


def test_from_geometry_multipolygon():
    a = _field_polygon(hole=False)
    b = shapely.affinity.translate(a, xoff=2 * DLON)
    f = from_geometry(MultiPolygon([a, b]), name="two")
    assert len(f.polygons) == 2 and f.area_m2 == pytest.approx(2 * 200 * 100, rel=0.01)
    raw = read_raw(EXAMPLE)
    assert raw.format == "geojson" and len(raw.polygons) == 1
