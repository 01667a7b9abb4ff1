"""The files a ground station flies, one module a format, each reading a :class:`~aerocover.mission.plan.FieldPlan`
or its :class:`~aerocover.mission.model.Mission`:

- ``mission.plan``: QGroundControl plan (:mod:`.qgc`);
- ``mission.waypoints``: QGC WPL 110 text (:mod:`.wpl`);
- ``mission.kml``, ``mission.geojson``, ``waypoints.csv`` (:mod:`.kml`, :mod:`.geojson`, :mod:`.table`);
- ``mission.kmz``: DJI's wayline file (WPML) for DJI Pilot 2 and FlightHub 2 (:mod:`.dji`), and
  ``mission.litchi.csv``: Litchi Mission Hub's CSV (:mod:`.litchi`), for a camera preset whose drone flies them;
- ``map.png`` (:mod:`.map`).

:mod:`.write` chooses the formats and writes the files, all of them or none. Nothing is imported here, so that
loading one format does not load the others (the map loads matplotlib).
"""
