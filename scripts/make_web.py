#!/usr/bin/env python3
"""Vendor the dashboard's third-party files under web/ from the npm registry (run once; the
results are committed, and the binary embeds them, so the page works offline).

    python3 scripts/make_web.py

- maplibre-gl (BSD-3-Clause): the dist files the page loads (ES modules: the library and its
  worker, the stylesheet) and the licence, copied byte for byte into web/vendor/maplibre-gl/.
- world-atlas (ISC; the data is Natural Earth, public domain): countries-50m.json, TopoJSON,
  decoded here into GeoJSON (coordinates rounded to 0.001 degrees, about 100 m, which is below
  the 1:50m scale's own resolution) as web/vendor/world-atlas/countries-50m.geojson, with the
  licence.

Deterministic: the same package versions give byte-identical files.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

MAPLIBRE = "maplibre-gl@6.22.0"
WORLD_ATLAS = "world-atlas@2.0.2"
ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "web" / "vendor"


def npm_pack(spec: str, into: Path) -> Path:
    """The unpacked `package/` folder of `spec` fetched with `npm pack`."""
    name = subprocess.run(
        ["npm", "pack", spec, "--silent"], cwd=into, check=True, capture_output=True, text=True
    ).stdout.strip().splitlines()[-1]
    with tarfile.open(into / name) as t:
        t.extractall(into / spec.split("@")[0], filter="data")
    return into / spec.split("@")[0] / "package"


def decode_arcs(topo: dict) -> list[list[list[float]]]:
    """The TopoJSON arcs as absolute lon/lat (delta-decoded, then the quantisation transform)."""
    t = topo.get("transform")
    arcs = []
    for arc in topo["arcs"]:
        x = y = 0
        points = []
        for p in arc:
            if t:
                x += p[0]
                y += p[1]
                (sx, sy), (tx, ty) = t["scale"], t["translate"]
                points.append([x * sx + tx, y * sy + ty])
            else:
                points.append([p[0], p[1]])
        arcs.append(points)
    return arcs


def ring(indices: list[int], arcs: list) -> list[list[float]]:
    """One ring from arc indices (a negative index ~i is arc i reversed); shared ends once."""
    out: list[list[float]] = []
    for i in indices:
        a = arcs[i] if i >= 0 else arcs[~i][::-1]
        out.extend(a if not out else a[1:])
    return [[round(x, 3), round(y, 3)] for x, y in out]


def geometry(g: dict, arcs: list) -> dict | None:
    if g["type"] == "Polygon":
        return {"type": "Polygon", "coordinates": [ring(r, arcs) for r in g["arcs"]]}
    if g["type"] == "MultiPolygon":
        return {
            "type": "MultiPolygon",
            "coordinates": [[ring(r, arcs) for r in poly] for poly in g["arcs"]],
        }
    return None


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        maplibre = npm_pack(MAPLIBRE, tmp)
        dest = OUT / "maplibre-gl"
        shutil.rmtree(dest, ignore_errors=True)
        dest.mkdir(parents=True)
        for f in ["maplibre-gl.mjs", "maplibre-gl-worker.mjs", "maplibre-gl.css"]:
            shutil.copyfile(maplibre / "dist" / f, dest / f)
        shutil.copyfile(maplibre / "LICENSE.txt", dest / "LICENSE.txt")

        atlas = npm_pack(WORLD_ATLAS, tmp)
        topo = json.loads((atlas / "countries-50m.json").read_text())
        arcs = decode_arcs(topo)
        features = []
        for g in topo["objects"]["countries"]["geometries"]:
            geom = geometry(g, arcs)
            if geom:
                features.append(
                    {
                        "type": "Feature",
                        "properties": {"name": g.get("properties", {}).get("name", "")},
                        "geometry": geom,
                    }
                )
        dest = OUT / "world-atlas"
        shutil.rmtree(dest, ignore_errors=True)
        dest.mkdir(parents=True)
        text = json.dumps({"type": "FeatureCollection", "features": features}, separators=(",", ":"))
        (dest / "countries-50m.geojson").write_text(text + "\n")
        shutil.copyfile(atlas / "LICENSE", dest / "LICENSE")
        print(f"{len(features)} countries, {len(text)} bytes of GeoJSON")
        for f in sorted(OUT.rglob("*")):
            if f.is_file():
                print(f"{f.relative_to(ROOT)}\t{f.stat().st_size}")


if __name__ == "__main__":
    main()
