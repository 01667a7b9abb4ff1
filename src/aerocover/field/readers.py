"""Read field boundaries from any vector file GDAL reads, and from WKT.

GeoPackage, FlatGeobuf, Esri File Geodatabase (``.gdb``), shapefiles (``.shp``
or zipped), KML/KMZ, GML, GeoJSON, DXF and every other vector format of the
GDAL that pyogrio's wheels bundle are read through :mod:`pyogrio`; a ``.wkt``
file through shapely. Every reader returns a :class:`RawField`: the polygons
in WGS84 lon/lat (the layer's CRS reprojected with pyproj), the field's name,
the properties of its feature, and notes of what was cleaned on the way
(unclosed rings closed, repeated vertices and zero-area spikes removed).

A file may hold several parcels. :func:`read_raw` plans one: the only polygon
feature, the one ``feature`` numbers (from 1, in the layer's order, as a GIS
lists them) or the one a ``where`` clause (OGR SQL, given to GDAL) selects;
with several and no choice it refuses with a list of the first few.
:func:`read_features` reads them all, for no-fly zones and batches.

>>> raw = read_raw("examples/fr_vineyard_rpg2022_846.geojson")   # doctest: +SKIP
>>> raw.format, raw.crs
('geojson', 'EPSG:4326')
"""

from __future__ import annotations

import json
import math
import os
import warnings
import zipfile
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import pyproj
import shapely
from shapely.geometry import MultiPolygon, Polygon

from .. import lean
from ..errors import InputError
from ..io import check_input_file

#: The names of the formats aerocover reports (``RawField.format``), by GDAL driver.
DRIVER_FORMATS = {
    "GeoJSON": "geojson",
    "GeoJSONSeq": "geojson",
    "KML": "kml",
    "LIBKML": "kml",
    "ESRI Shapefile": "shapefile",
    "GPKG": "gpkg",
    "FlatGeobuf": "flatgeobuf",
    "OpenFileGDB": "filegdb",
    "GML": "gml",
    "DXF": "dxf",
}

#: The formats named in the documentation; any other GDAL vector format is read too.
FORMATS = ("geojson", "gpkg", "flatgeobuf", "filegdb", "shapefile", "kml", "kmz", "gml", "dxf", "wkt")

#: Attributes that name a parcel, in the order they are looked for.
NAME_FIELDS = ("name", "Name", "NAME", "nom", "NOM", "label", "Label", "LABEL", "id_parcel", "ID_PARCEL")

#: Features listed when a file holds several and none is chosen.
LISTED = 5

#: How far (degrees) a field may lie outside its projected CRS's area of use before the CRS is called wrong.
AREA_OF_USE_MARGIN_DEG = 1.0

_GEOD = pyproj.Geod(ellps="WGS84")


@dataclass(frozen=True)
class RawField:
    """Polygons as read, in WGS84 lon/lat, before validation and projection."""

    polygons: tuple[Polygon, ...]
    name: str
    format: str
    properties: dict = field(default_factory=dict)
    crs: str = "EPSG:4326"
    layer: str = ""
    feature: int | None = None
    notes: tuple[str, ...] = ()

    @property
    def geometry(self) -> Polygon | MultiPolygon:
        return self.polygons[0] if len(self.polygons) == 1 else MultiPolygon(list(self.polygons))


@dataclass(frozen=True)
class Feature:
    """One polygon feature of a layer: its number (from 1, in the layer's order), GDAL's id, its polygons."""

    number: int
    fid: int
    polygons: tuple[Polygon, ...]
    properties: dict
    notes: tuple[str, ...] = ()

    def label(self, stem: str) -> str:
        """The feature's name attribute, else the file's stem and the feature's number."""
        for key in NAME_FIELDS:
            value = self.properties.get(key)
            if value is not None and str(value).strip():
                return str(value).strip()
        return f"{stem}-{self.number}"


@dataclass(frozen=True)
class Layer:
    """The polygon features of one layer (or of all a KML's folders), in lon/lat."""

    path: Path
    name: str
    format: str
    crs: str
    features: tuple[Feature, ...]
    notes: tuple[str, ...] = ()


def read_raw(
    path: str | Path,
    format: str | None = None,
    *,
    layer: str | None = None,
    feature: int | None = None,
    where: str | None = None,
    crs: str | None = None,
) -> RawField:
    """The one parcel of a boundary file: its polygons in lon/lat, name and properties.

    Parameters
    ----------
    path : path
        Any vector file GDAL reads (a ``.gdb`` folder too), or ``.wkt``.
    format : str, optional
        ``"wkt"``, or a GDAL driver name, where the extension does not tell.
    layer : str, optional
        The layer to read, in a file of several.
    feature : int, optional
        The parcel's number, from 1, in the layer's order (after ``where``).
    where : str, optional
        An OGR SQL ``WHERE`` clause that picks the parcel.
    crs : str, optional
        The CRS of a file that does not carry one (``"EPSG:2154"``).

    Raises
    ------
    InputError
        One line: missing, unreadable or empty file; several layers or parcels
        and none chosen (with a list); a bad ``where``; no CRS and numbers that
        are not lon/lat.
    """
    lay = read_features(path, format, layer=layer, where=where, crs=crs, feature=feature)
    chosen = _choose(lay, feature, where)
    notes = lay.notes + chosen.notes
    several = feature is not None or len(lay.features) > 1 or where is not None
    name = chosen.label(lay.path.stem) if several or _has_name(chosen) else (lay.name or lay.path.stem)
    return RawField(
        chosen.polygons,
        name,
        lay.format,
        chosen.properties,
        crs=lay.crs,
        layer=lay.name,
        feature=chosen.number if several else None,
        notes=notes,
    )


def read_polygons(path: str | Path, *, crs: str | None = None) -> RawField:
    """All the polygons of a file (every feature of its polygon layers), for zones such as no-fly areas."""
    lay = read_features(path, crs=crs, all_layers=True)
    polygons = tuple(p for f in lay.features for p in f.polygons)
    notes = lay.notes + tuple(n for f in lay.features for n in f.notes)
    return RawField(polygons, lay.path.stem, lay.format, {}, crs=lay.crs, layer=lay.name, notes=notes)


def read_features(
    path: str | Path,
    format: str | None = None,
    *,
    layer: str | None = None,
    where: str | None = None,
    crs: str | None = None,
    all_layers: bool = False,
    feature: int | None = None,
) -> Layer:
    """Every polygon feature of a file's layer, in lon/lat, with its number from 1.

    With ``feature``, a layer of one GDAL layer is read a chunk at a time up
    to that feature, and only it is kept: a parcel of a register of
    hundreds of thousands is read without holding the others.
    """
    check_crs(crs)
    raw = os.fspath(path)
    path = Path(path)
    if raw.startswith("/vsi"):  # a path in one of GDAL's virtual file systems (/vsizip/, /vsicurl/, ...), as given
        return _cleaned(_read_gdal(path, format, layer, where, crs, all_layers, feature, source=raw))
    check_file(path)
    if (format or "").lower() == "wkt" or (format is None and _is_wkt(path)):
        if layer or where:
            raise InputError(f"{path}: a WKT file has no layers or attributes, so --layer and --where do not apply")
        return _cleaned(_read_wkt(path, crs))
    if format is None and path.suffix.lower() in (".geojson", ".json"):
        _check_json(path)
    return _cleaned(_read_gdal(path, format, layer, where, crs, all_layers, feature))


def check_file(path: Path) -> None:
    """Refuse what is not a file to read: missing, a folder (but a File Geodatabase's), a device or a pipe."""
    if path.suffix.lower() == ".gdb" and path.is_dir():
        return
    check_input_file(path, "a field boundary file", " (a File Geodatabase folder ends in .gdb)")


def _cleaned(lay: Layer) -> Layer:
    features = []
    for f in lay.features:
        polygons, notes = clean(f.polygons)
        if polygons:
            features.append(replace(f, polygons=polygons, notes=f.notes + notes))
    if not features:
        raise InputError(f"{lay.path}: no polygon with an area in the file")
    return replace(lay, features=tuple(features))


def _has_name(f: Feature) -> bool:
    return any(f.properties.get(k) is not None and str(f.properties.get(k)).strip() for k in NAME_FIELDS)


def _choose(lay: Layer, feature: int | None, where: str | None) -> Feature:
    """The one feature asked for, or the only one; else a one-line list of the first few."""
    count = len(lay.features)
    if feature is not None:
        match = [f for f in lay.features if f.number == feature]
        if match:
            return match[0]
        if not 1 <= feature <= count:
            among = f" among those --where {where!r} selects" if where else ""
            raise InputError(f"{lay.path}: --feature {feature} does not exist; the layer holds {count} parcel(s){among}, numbered from 1")
        return lay.features[feature - 1]
    if count == 1:
        return lay.features[0]
    listed = "; ".join(_describe(f, lay.path.stem) for f in lay.features[:LISTED])
    more = f"; and {count - LISTED} more" if count > LISTED else ""
    what = f"--where {where!r} selects {count} parcels" if where else f"the file holds {count} parcels"
    raise InputError(f"{lay.path}: {what}; pick one with --feature N (from 1) or --where \"SQL\": {listed}{more}")


def _describe(f: Feature, stem: str) -> str:
    area = sum(abs(_GEOD.geometry_area_perimeter(shapely.orient_polygons(p))[0]) for p in f.polygons) / 10_000.0
    named = f" {f.label(stem)}" if _has_name(f) else ""
    return f"{f.number}{named} ({area:.2f} ha)"


# ----------------------------------------------------------------------------
# GDAL through pyogrio


def _gdal_path(path: Path, source: str | None = None) -> str:
    """The path GDAL opens: a File Geodatabase inside a zip is opened inside it (``source``: a GDAL path as given)."""
    if source is not None:
        return source
    if path.suffix.lower() == ".zip":
        try:
            with zipfile.ZipFile(path) as z:
                names = z.namelist()
        except zipfile.BadZipFile:
            raise InputError(f"{path}: not a zip archive") from None
        gdbs = sorted({n[: n.lower().index(".gdb/") + 4] for n in names if ".gdb/" in n.lower()})  # the folder, as named
        if gdbs and not any(n.lower().endswith((".shp", ".kml", ".gpkg", ".geojson")) for n in names):
            return f"/vsizip/{path}/{gdbs[0]}"
        vector = [n for n in names if n.lower().endswith((".shp", ".kml", ".gpkg", ".geojson", ".fgb", ".gml", ".dxf"))]
        if not vector:
            raise InputError(f"{path}: the archive holds no .shp, .kml, .gpkg, .geojson or .gdb")
        folders = {n.rsplit("/", 1)[0] if "/" in n else "" for n in vector}
        if len(folders) == 1 and (folder := folders.pop()):  # all in one folder of the archive: GDAL opens that folder
            return f"/vsizip/{path}/{folder}"
    return str(path)


def list_layers(path: Path, driver: str | None = None, source: str | None = None) -> tuple[str, list[tuple[str, str]]]:
    """The path GDAL opens and the file's layers (name, geometry type); one line if GDAL cannot read it or it has none."""
    pyogrio = lean.pyogrio()
    from pyogrio.errors import DataSourceError

    source = _gdal_path(path, source)
    if driver:
        source = f"{driver}:{source}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            layers = [(str(n), str(t)) for n, t in pyogrio.list_layers(source)]
    except DataSourceError as e:
        raise _unreadable(path, e) from None
    if not layers:
        raise InputError(f"{path}: the file holds no layer")
    return source, layers


def check_layer(path: Path, names: list[str], layer: str) -> str:
    """``layer``, if the file has it; else one line naming the layers it has."""
    if layer not in names:
        raise InputError(f"{path}: no layer {layer!r}; the layers are {', '.join(names)}")
    return layer


def read_error(path: Path, layer: str, where: str | None, e: Exception) -> InputError:
    """The line for a layer GDAL cannot read: the ``where`` clause it refused, or the layer."""
    from pyogrio.errors import DataSourceError

    if isinstance(e, DataSourceError):
        return _unreadable(path, e)
    if where:
        return InputError(f"{path}: --where {where!r} is not a clause GDAL accepts here ({_first_line(e)})")
    return InputError(f"{path}: layer {layer!r} cannot be read ({_first_line(e)})")


#: Features read at a time while looking for the one asked for (``--feature``).
FEATURE_CHUNK = 2048


def _read_gdal(path: Path, driver: str | None, layer: str | None, where: str | None, crs: str | None, all_layers: bool,
               feature: int | None = None, source: str | None = None) -> Layer:
    pyogrio = lean.pyogrio()
    from pyogrio.errors import DataLayerError, DataSourceError, FieldError, GeometryError

    source, layers = list_layers(path, driver, source)
    try:
        with warnings.catch_warnings():  # an unclosed ring: said once the features are read
            warnings.simplefilter("ignore", RuntimeWarning)
            info = pyogrio.read_info(source, layer=layers[0][0])
    except DataSourceError as e:
        raise _unreadable(path, e) from None
    fmt = DRIVER_FORMATS.get(info.get("driver", ""), str(info.get("driver", "")).lower())
    if fmt == "kml" and path.suffix.lower() == ".kmz":
        fmt = "kmz"
    names = [n for n, _ in layers]
    wanted = [check_layer(path, names, layer)] if layer is not None else names
    read: list[tuple[str, str, list[Feature], tuple[str, ...]]] = []
    # one parcel asked for in a layer of one (not a KML's folders): read up to it, a chunk at a time
    stream = feature is not None and feature >= 1 and len(wanted) == 1 and fmt not in ("kml", "kmz")
    for name in wanted:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", RuntimeWarning)
                if stream:
                    meta, fids, geoms, values, first = _read_up_to(pyogrio, source, name, where, feature, path)
                else:
                    meta, fids, geoms, values = pyogrio.raw.read(source, layer=name, where=where, return_fids=True)
                    first = 1
        except (DataLayerError, DataSourceError, FieldError, GeometryError) as e:
            raise read_error(path, name, where, e) from None
        fields = [str(f) for f in meta["fields"]]
        layer_crs = meta.get("crs") or crs
        if crs is not None and meta.get("crs") and not _same_crs(meta["crs"], crs):
            raise InputError(f"{path}: the file declares its coordinate system ({_crs_label(pyproj.CRS.from_user_input(meta['crs']))});"
                             f" --crs {crs} is for a file that declares none")
        features: list[Feature] = []
        unclosed = any("closed ring" in str(w.message) for w in caught)
        for k in range(len(fids)):
            polygons, notes = _polygons_of(geoms[k], path)
            if not polygons:
                continue
            props = {f: _plain(values[j][k]) for j, f in enumerate(fields)}
            features.append(Feature(0, int(fids[k]), tuple(polygons), props, notes))
        layer_notes = ("closed an unclosed ring",) if unclosed else ()
        if features:
            read.append((name, layer_crs, features, layer_notes))
    if not read:
        kinds = ", ".join(sorted({t for _, t in layers})) or "nothing"
        if where:
            raise InputError(f"{path}: --where {where!r} selects no polygon feature")
        raise InputError(f"{path}: no polygon in the file, so it is not a field boundary (its layers hold {kinds})")
    if len(read) > 1 and not all_layers and fmt not in ("kml", "kmz"):
        listed = ", ".join(f"{n} ({len(fs)} polygon features)" for n, _, fs, _ in read)
        raise InputError(f"{path}: {len(read)} layers hold polygons; pick one with --layer NAME: {listed}")
    # a KML's folders are GDAL layers: they are read as one, numbered in order (from the first read, streaming)
    features = [replace(f, number=first + i) for i, f in enumerate(f for _, _, fs, _ in read for f in fs)]
    crs_names = {c for _, c, _, _ in read}
    if len(crs_names) > 1:
        raise InputError(f"{path}: its layers are in different coordinate systems ({', '.join(map(str, crs_names))})")
    layer_crs = crs_names.pop()
    features, crs_name = _to_lonlat(features, layer_crs, path)
    notes = tuple(dict.fromkeys(n for _, _, _, ns in read for n in ns))
    return Layer(path, read[0][0] if len(read) == 1 else "", fmt, crs_name, tuple(features), notes)


def _first_line(e: Exception, path: Path | None = None) -> str:
    text = str(e).strip().splitlines()
    line = (text[0] if text else e.__class__.__name__).rstrip(".")
    if path is not None:  # GDAL names the file; the message already does
        line = line.replace(f"/vsizip/{path}", "").replace(str(path), "").replace("  ", " ")
        line = line.replace("ERROR parsing kml :", "").replace(": ;", ";").strip(" :;")
    return line


#: What a file is called by its extension, for the message when GDAL cannot read it.
KINDS = {
    ".kml": "KML", ".kmz": "KMZ", ".gpkg": "GeoPackage", ".shp": "a shapefile", ".zip": "a zip archive GDAL reads",
    ".fgb": "FlatGeobuf", ".gml": "GML", ".dxf": "DXF", ".gdb": "a File Geodatabase", ".geojson": "GeoJSON",
    ".json": "GeoJSON",
}


def _unreadable(path: Path, e: Exception) -> InputError:
    kind = KINDS.get(path.suffix.lower(), "a vector file GDAL reads")
    return InputError(f"{path}: not {kind} ({_first_line(e, path)})")


def _plain(value):
    """An attribute value as JSON knows it."""
    if value is None:
        return None
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)):
        return value
    text = str(value)
    return None if text in ("NaT", "nan") else text


def _polygons_of(wkb, path: Path) -> tuple[list[Polygon], tuple[str, ...]]:
    """The polygons of one feature's geometry; a closed polyline (DXF, GPX) is taken as a polygon."""
    if wkb is None:
        return [], ()
    try:
        geom = shapely.from_wkb(wkb)
    except shapely.errors.GEOSException:
        geom = shapely.from_wkb(wkb, on_invalid="fix")  # an unclosed ring, closed
    if geom is None or geom.is_empty:
        return [], ()
    polygons = _polygon_parts(geom)
    if polygons:
        return polygons, ()
    rings = [Polygon(g.coords) for g in _line_parts(geom) if g.is_closed and len(g.coords) >= 4]
    rings = [r for r in rings if r.area > 0]
    return rings, (("a closed polyline is taken as the boundary",) if rings else ())


def _polygon_parts(geom) -> list[Polygon]:
    """The polygons in a geometry; other geometry types are ignored."""
    if geom is None or geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    if isinstance(geom, MultiPolygon):
        return list(geom.geoms)
    if hasattr(geom, "geoms"):
        return [p for g in geom.geoms for p in _polygon_parts(g)]
    return []


def _line_parts(geom) -> list:
    if geom.geom_type in ("LineString", "LinearRing"):
        return [geom]
    return [p for g in getattr(geom, "geoms", []) for p in _line_parts(g)]


def _to_lonlat(features: list[Feature], crs_name: str | None, path: Path) -> tuple[list[Feature], str]:
    """The features in WGS84 lon/lat; a file without a CRS must already be lon/lat."""
    if not crs_name:
        xy = np.concatenate([shapely.get_coordinates(p) for f in features for p in f.polygons])
        if (np.abs(xy) > 1000).any():  # metres (a little past 180 or 90 is left to the range checks, with their hints)
            k = int(np.argmax((np.abs(xy) > 1000).any(axis=1)))
            raise InputError(
                f"{path}: the file has no coordinate system and its coordinates ({xy[k, 0]:.1f}, {xy[k, 1]:.1f}) are not"
                " lon/lat degrees; give the system with --crs (for example --crs EPSG:2154)"
            )
        return features, "EPSG:4326"
    try:
        source, name, transformer, use = _to_wgs84(str(crs_name))
    except pyproj.exceptions.CRSError:
        raise InputError(f"{path}: its coordinate system {str(crs_name)[:60]!r} is not one pyproj knows") from None
    if transformer is None:
        return features, name
    if source.is_geocentric:
        raise InputError(f"{path}: its coordinate system {name} is geocentric, not a map projection or lon/lat")

    def lonlat(g):
        return shapely.transform(g, lambda xy: np.column_stack(transformer.transform(xy[:, 0], xy[:, 1])))

    out = [replace(f, polygons=tuple(lonlat(p) for p in f.polygons)) for f in features]
    xy = np.concatenate([shapely.get_coordinates(p) for f in out for p in f.polygons])
    if not np.isfinite(xy).all():
        raise InputError(f"{path}: its coordinates do not reproject from {name} to lon/lat (outside the system's area?)")
    if use is not None and not source.is_geographic:
        lon, lat = xy.mean(axis=0)
        margin = AREA_OF_USE_MARGIN_DEG
        inside = use.south - margin <= lat <= use.north + margin and (
            use.west - margin <= lon <= use.east + margin if use.west <= use.east else lon >= use.west - margin or lon <= use.east + margin
        )
        if not inside:
            raise InputError(
                f"{path}: in {name} its coordinates fall at lon {lon:.4f}, lat {lat:.4f}, outside the area the system is"
                f" made for ({use.name}); is the file's coordinate system the right one?"
            )
    return out, name


@lru_cache(maxsize=32)
def _to_wgs84(crs_name: str):
    """A layer's CRS, its name, the transformer to lon/lat (``None`` for lon/lat already) and its area of use:
    made once per CRS, as a batch reads parcel after parcel in it."""
    source = pyproj.CRS.from_user_input(crs_name)
    name = _crs_label(source)
    if source.equals(pyproj.CRS.from_epsg(4326), ignore_axis_order=True) or name == "OGC:CRS84":
        return source, name, None, None
    return source, name, pyproj.Transformer.from_crs(source, 4326, always_xy=True), source.area_of_use


def check_crs(crs: str | None) -> None:
    """Refuse a ``--crs`` pyproj does not know, before any file is read."""
    if crs is None:
        return
    try:
        pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError:
        raise InputError(f"--crs {crs!r} is not a coordinate system pyproj knows (EPSG:2154, EPSG:32631, ...)") from None


def _same_crs(a, b) -> bool:
    try:
        return pyproj.CRS.from_user_input(a).equals(pyproj.CRS.from_user_input(b), ignore_axis_order=True)
    except pyproj.exceptions.CRSError:
        return False


def _read_up_to(pyogrio, source: str, name: str, where: str | None, feature: int, path: Path):
    """The layer's features from the ``feature``-th polygon one on (at most a chunk), read a chunk at a time:
    ``(meta, fids, geoms, values, number of the first)``; the features before it are counted, not kept."""
    seen, skip = 0, 0
    while True:
        meta, fids, geoms, values = pyogrio.raw.read(source, layer=name, where=where, return_fids=True,
                                                     skip_features=skip, max_features=FEATURE_CHUNK)
        if len(fids) == 0:
            among = f" among those --where {where!r} selects" if where else ""
            raise InputError(f"{path}: --feature {feature} does not exist; the layer holds {seen} parcel(s){among}, numbered from 1")
        has = np.array([bool(_polygons_of(g, path)[0]) if g is not None else False for g in geoms], dtype=bool)
        count = int(has.sum())
        if seen + count >= feature:
            k = int(np.flatnonzero(np.cumsum(has) == feature - seen)[0])
            return meta, fids[k:k + 1], geoms[k:k + 1], [v[k:k + 1] for v in values], feature
        seen += count
        skip += len(fids)


def _crs_label(crs: pyproj.CRS) -> str:
    auth = crs.to_authority(min_confidence=70)
    return f"{auth[0]}:{auth[1]}" if auth else crs.name


# ----------------------------------------------------------------------------
# GeoJSON: parsed first, for a precise message when it is not JSON


#: GeoJSON files larger than this are not parsed first for a precise message (GDAL reads them, and says what is wrong).
JSON_CHECK_BYTES = 32 * 1024 * 1024


def _check_json(path: Path) -> None:
    if path.stat().st_size > JSON_CHECK_BYTES:
        return
    text = _read_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not GeoJSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    except RecursionError:
        raise InputError(f"{path}: not a field boundary: its JSON is nested too deeply to read") from None
    if not isinstance(data, dict) or "type" not in data:
        raise InputError(f"{path}: not GeoJSON (no 'type' member)")


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.__class__.__name__})") from None


# ----------------------------------------------------------------------------
# WKT


def _is_wkt(path: Path) -> bool:
    if path.suffix.lower() == ".wkt":
        return True
    if path.is_dir() or path.suffix.lower() not in ("", ".txt"):
        return False
    try:
        head = path.read_bytes()[:64].decode("utf-8-sig", "replace").lstrip().upper()
    except OSError:
        return False
    return head.startswith(("POLYGON", "MULTIPOLYGON", "GEOMETRYCOLLECTION"))


def _read_wkt(path: Path, crs: str | None) -> Layer:
    text = _read_text(path).strip()
    try:
        geom = shapely.from_wkt(text)
    except shapely.errors.GEOSException as e:
        first = text.splitlines()[0][:40] if text else ""
        raise InputError(f"{path}: not WKT ({first!r}: {str(e).splitlines()[0]})") from None
    parts = _polygon_parts(geom)
    if not parts:
        if geom.is_empty:
            raise InputError(f"{path}: the WKT geometry is empty")
        raise InputError(f"{path}: the WKT is a {geom.geom_type}, not a POLYGON or MULTIPOLYGON")
    features, crs_name = _to_lonlat([Feature(1, 0, tuple(parts), {})], crs, path)
    return Layer(path, "", "wkt", crs_name, tuple(features))


# ----------------------------------------------------------------------------
# cleaning: what GIS files carry that a boundary should not


def clean(polygons: tuple[Polygon, ...]) -> tuple[tuple[Polygon, ...], tuple[str, ...]]:
    """Polygons in 2D without repeated vertices or zero-area spikes, and what was removed, said in words."""
    repeated = spikes = 0
    out = []
    for p in polygons:
        p = shapely.force_2d(p)
        rings = []
        for ring in [p.exterior, *p.interiors]:
            coords, r, s = _clean_ring(np.asarray(ring.coords))
            repeated += r
            spikes += s
            rings.append(coords)
        if len(rings[0]) < 3:
            continue
        polygon = Polygon(rings[0], [h for h in rings[1:] if len(h) >= 3 and Polygon(h).area > 0])
        if polygon.area > 0 or not polygon.is_valid:  # an invalid one is left to the checks, which say why
            out.append(polygon)
    notes = []
    if repeated:
        notes.append(f"removed {repeated} repeated vertice{'s' if repeated > 1 else ''}")
    if spikes:
        notes.append(f"removed {spikes} zero-area spike{'s' if spikes > 1 else ''}")
    return tuple(out), tuple(notes)


def _clean_ring(coords: np.ndarray) -> tuple[np.ndarray, int, int]:
    """A ring's vertices (open) without repeats or spikes, the count of each removed."""
    pts = coords[:-1] if len(coords) > 1 and np.array_equal(coords[0], coords[-1]) else coords
    repeated = spikes = 0
    keep = [pts[0]] if len(pts) else []
    for q in pts[1:]:
        if np.array_equal(q, keep[-1]):
            repeated += 1
        else:
            keep.append(q)
    while len(keep) > 1 and np.array_equal(keep[0], keep[-1]):
        keep.pop()
        repeated += 1
    pts = list(keep)
    # a spike: the boundary goes out and comes straight back (the turn at a vertex is 180 degrees)
    scale = math.cos(math.radians(float(np.mean([q[1] for q in pts])))) if pts and abs(pts[0][1]) <= 90 else 1.0
    changed = True
    while changed and len(pts) > 3:
        changed = False
        for i in range(len(pts)):
            a, b, c = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            u = ((a[0] - b[0]) * scale, a[1] - b[1])
            v = ((c[0] - b[0]) * scale, c[1] - b[1])
            nu, nv = math.hypot(*u), math.hypot(*v)
            if nu == 0 or nv == 0:
                pts.pop(i)
                repeated += 1
                changed = True
                break
            cross = (u[0] * v[1] - u[1] * v[0]) / (nu * nv)
            dot = u[0] * v[0] + u[1] * v[1]
            if abs(cross) < 1e-9 and dot > 0:
                pts.pop(i)
                spikes += 1
                changed = True
                break
    return np.asarray(pts), repeated, spikes


__all__ = [
    "DRIVER_FORMATS",
    "FORMATS",
    "Feature",
    "Layer",
    "RawField",
    "clean",
    "read_features",
    "read_polygons",
    "read_raw",
    "check_layer",
    "list_layers",
    "read_error",
]
