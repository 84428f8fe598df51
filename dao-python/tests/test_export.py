"""dao.export: the files a ground station loads, read back by parsers dao did not write.

pymavlink's waypoint loader reads the `QGC WPL 110` files, the `geojson` package validates the
GeoJSON, and pyproj (PROJ) projects the exported latitudes and longitudes back onto the grid:
the reference for the geodesy is PROJ itself, not dao's own inverse.
"""

import json
import math
import subprocess

import numpy as np
import pytest

import dao

geojson = pytest.importorskip("geojson")
mavwp = pytest.importorskip("pymavlink.mavwp")
pyproj = pytest.importorskip("pyproj")

#: MAV_CMD_NAV_WAYPOINT and MAV_CMD_DO_CHANGE_SPEED.
NAV_WAYPOINT, CHANGE_SPEED = 16, 178


@pytest.fixture(scope="module")
def bay():
    """The paper's preset on 11 x 11 points, K = 30, over Monterey Bay, and its plan."""
    s = dao.preset_paper(grid=11, steps=30, geography="local")
    return s, dao.plan(s, max_iters=15).controls


def to_grid(geography):
    """A pyproj transformer from (lon, lat) to metres east and north of the grid's origin."""
    o, p = geography["origin"], geography["projection"]
    if p == "local":
        crs = f"+proj=aeqd +lat_0={o['lat']!r} +lon_0={o['lon']!r} +ellps=WGS84 +units=m"
    else:
        zone = p["utm"].get("zone") or int((o["lon"] + 180) // 6) + 1
        south = " +south" if p["utm"].get("south", o["lat"] < 0) else ""
        crs = f"+proj=utm +zone={zone}{south} +ellps=WGS84 +units=m"
    t = pyproj.Transformer.from_crs("EPSG:4326", pyproj.CRS.from_proj4(crs), always_xy=True)
    x0, y0 = t.transform(o["lon"], o["lat"])
    return lambda lon, lat: (np.array(t.transform(lon, lat)).T - (x0, y0)).T


def test_pymavlink_reads_the_waypoints_back(bay, tmp_path):
    s, u = bay
    files = dao.export(s, u, out=tmp_path)
    collection = json.loads(files["plan.geojson"])
    plane = to_grid(s.geography)
    metres = s.geography["metres_per_unit"]
    paths = dao.waypoints(s, u)
    for v in range(s.vehicles):
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(tmp_path / f"vehicle-{v}.waypoints")) == loader.count() > 2
        items = [loader.wp(i) for i in range(loader.count())]
        assert items[0].seq == 0 and items[0].command == NAV_WAYPOINT, "item 0 is the home position"
        navs = [(w.x, w.y, w.z) for w in items[1:] if w.command == NAV_WAYPOINT]
        marks = [f for f in collection["features"] if f["properties"]["kind"] == "waypoint" and f["properties"]["vehicle"] == v]
        assert len(navs) == len(marks)
        for (lat, lon, alt), mark in zip(navs, marks):
            assert alt == s.geography["altitude"]
            assert abs(lat - mark["geometry"]["coordinates"][1]) <= 1e-7
            assert abs(lon - mark["geometry"]["coordinates"][0]) <= 1e-7
            # PROJ puts the waypoint where dao's rollout put the vehicle at that step (1 mm).
            step = mark["properties"]["step"]
            assert np.abs(plane(lon, lat) - paths[v, step] * metres).max() < 1e-3
        # Each commanded speed is the segment's ground speed: the geodesic length over the time
        # (to 0.1 %: dao measures the segment on the plane, the geodesic is on the ellipsoid).
        geod = pyproj.Geod(ellps="WGS84")
        speeds = [w.param2 for w in items if w.command == CHANGE_SPEED]
        assert speeds and all(x >= 0 for x in speeds)
        first = marks[1]["properties"]
        a, b = marks[0]["geometry"]["coordinates"], marks[1]["geometry"]["coordinates"]
        distance = geod.inv(a[0], a[1], b[0], b[1])[2]
        seconds = first["time"] - marks[0]["properties"]["time"]
        assert math.isclose(first["speed"], distance / seconds, rel_tol=1e-3)
        assert math.isclose(speeds[0], first["speed"], rel_tol=1e-12)
    plan = json.loads((tmp_path / "vehicle-0.plan").read_text())
    assert plan["fileType"] == "Plan" and plan["mission"]["items"][0]["command"] == NAV_WAYPOINT


def test_the_geojson_is_valid(bay):
    s, u = bay
    text = dao.export(s, u, formats=["geojson"])["plan.geojson"]
    collection = geojson.loads(text)
    assert collection.is_valid, collection.errors()
    kinds = {}
    for f in collection["features"]:
        assert f.is_valid, f.errors()
        kinds[f["properties"]["kind"]] = kinds.get(f["properties"]["kind"], 0) + 1
        if f["properties"]["kind"] == "path":
            assert len(f["properties"]["times"]) == len(f["geometry"]["coordinates"]) == s.steps + 1
    assert kinds["path"] == kinds["start"] == s.vehicles
    assert kinds["target"] == 1 and kinds["forecast_variance"] == s.nx * s.ny


@pytest.mark.parametrize("projection", ["local", "utm"])
def test_pyproj_agrees_to_a_millimetre_over_100_km(projection):
    # 11 x 11 points 10 km apart: cells of 10 km, corners over a 110 km square.
    d = dao.preset_paper(grid=11, steps=4, geography=projection).to_dict()
    d["geography"]["metres_per_unit"] = 1000.0
    s = dao.load(d)
    text = dao.export(s, formats=["geojson"])["plan.geojson"]
    plane = to_grid(s.geography)
    h = 100.0 / (s.nx - 1)
    worst = 0.0
    for f in json.loads(text)["features"]:
        if f["properties"]["kind"] != "forecast_variance":
            continue
        cell = f["properties"]["cell"]
        centre = np.array([cell % s.nx, cell // s.nx]) * h * 1000.0
        ring = np.array(f["geometry"]["coordinates"][0])
        xy = plane(ring[:, 0], ring[:, 1]).T
        # Each corner lies half a spacing from the cell's point along both axes.
        worst = max(worst, np.abs(np.abs(xy - centre) - h * 500.0).max())
    assert worst < 1e-3, f"{worst * 1e3:.3g} mm"


def test_python_and_dao_host_write_the_same_files(bay, dao_host, tmp_path):
    s, _ = bay
    scenario = tmp_path / "bay.json"
    scenario.write_text(s.to_json())
    cmd = [str(dao_host), "plan", str(scenario), "--max-iters", "15", "-o", str(tmp_path / "plan.json")]
    subprocess.run(cmd, check=True, capture_output=True)
    subprocess.run([str(dao_host), "export", str(scenario), str(tmp_path / "plan.json"), "--every", "4", "-o", str(tmp_path / "host")], check=True, capture_output=True)
    controls = json.loads((tmp_path / "plan.json").read_text())["controls"]
    files = dao.export(dao.load(str(scenario)), np.array(controls), every=4)
    assert sorted(files) == sorted(p.name for p in (tmp_path / "host").iterdir())
    for name, text in files.items():
        assert (tmp_path / "host" / name).read_text() == text, name


def test_bad_exports_name_the_argument(bay):
    s, u = bay
    cases = [
        (dict(scenario=dao.preset_paper(grid=5, steps=4), controls=None), "geography"),
        (dict(formats=["kml"]), "formats"),
        (dict(every=0), "every"),
        (dict(every=-3), "every"),
        (dict(tolerance=float("nan")), "tolerance"),
        (dict(controls=np.zeros((2, 3, 2))), "controls"),
    ]
    for kwargs, name in cases:
        args = dict(scenario=s, controls=u)
        args.update(kwargs)
        with pytest.raises(dao.DaoError, match=name):
            dao.export(**args)
    with pytest.raises(dao.DaoError, match="geography"):
        dao.preset_mission(grid=5, steps=4, geography="mercator")
