"""Draw a plan's GeoJSON (`dao-host export` or `dao.export`) on a latitude/longitude graticule.

    dao-host preset mission --geography local -o bay.json
    dao-host plan bay.json -o plan.json
    dao-host export bay.json plan.json -o bay
    python dao-python/examples/plot_geojson.py bay/plan.geojson --out bay.png

Reads the file with nothing but `json` (so it also shows what the file holds): the forecast
variance polygons shaded, the target region outlined, each vehicle's path with its waypoints
(labelled with their times in minutes) and its start. The axes are longitude and latitude,
drawn at equal ground scale for the map's middle latitude.
"""

import argparse
import json
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("geojson", type=pathlib.Path, help="the plan.geojson file")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("plan-map.png"), help="the PNG to write")
    args = parser.parse_args()
    collection = json.loads(args.geojson.read_text())
    by_kind = {}
    for f in collection["features"]:
        by_kind.setdefault(f["properties"]["kind"], []).append(f)

    fig, ax = plt.subplots(figsize=(8, 7.5))
    cells = by_kind.get("forecast_variance", [])
    if cells:
        shapes = PolyCollection([f["geometry"]["coordinates"][0] for f in cells], cmap="magma_r", linewidths=0)
        shapes.set_array([f["properties"]["variance"] for f in cells])
        ax.add_collection(shapes)
        fig.colorbar(shapes, ax=ax, shrink=0.8, label="forecast variance")
    for f in by_kind.get("target", []):
        for polygon in f["geometry"]["coordinates"]:
            ring = polygon[0]
            ax.plot([p[0] for p in ring], [p[1] for p in ring], color="tab:green", lw=0.8)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for f in by_kind.get("path", []):
        v = f["properties"]["vehicle"]
        line = f["geometry"]["coordinates"]
        colour = colours[v % len(colours)]
        ax.plot([p[0] for p in line], [p[1] for p in line], color=colour, lw=1.5, label=f"vehicle {v}")
        marks = [w for w in by_kind.get("waypoint", []) if w["properties"]["vehicle"] == v]
        ax.scatter([w["geometry"]["coordinates"][0] for w in marks], [w["geometry"]["coordinates"][1] for w in marks],
                   s=12, color=colour, zorder=3)
        for w in marks[:: max(1, len(marks) // 6)]:
            x, y = w["geometry"]["coordinates"]
            ax.annotate(f"{w['properties']['time'] / 60:.0f} min", (x, y), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    for f in by_kind.get("start", []):
        ax.plot(*f["geometry"]["coordinates"], marker="s", color="black", ms=6, zorder=4)

    ax.autoscale()
    lat = sum(ax.get_ylim()) / 2
    ax.set_aspect(1 / math.cos(math.radians(lat)))
    ax.grid(True, color="0.6", lw=0.5, ls=":")
    ax.set_xlabel("longitude (degrees east)")
    ax.set_ylabel("latitude (degrees north)")
    p = collection.get("properties", {})
    ax.set_title(f"{args.geojson.name}: {p.get('metres_per_unit', '?')} m per unit, {p.get('step_seconds', '?')} s per step")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
