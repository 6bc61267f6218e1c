#!/usr/bin/env bash
# Renders docs/terrain_cumberland.png with the binary's own rasters: the reachable height over the
# Cumberland Mountains without and with --dem, over a hillshade of the DEM, with the sites.
#   ./scripts/terrain_picture.sh [path/to/reachmap]   (default target/debug/reachmap)
# Needs gdal-bin and the .venv's numpy + matplotlib (scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/debug/reachmap}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
bbox="-84.41,36.45,-84.08,36.73"
res=200
"$bin" raster --aircraft c182 --sites data/sites/cumberland.csv --bbox "$bbox" --res-m "$res" \
  --out "$work/flat.tif"
"$bin" raster --aircraft c182 --sites data/sites/cumberland.csv --bbox "$bbox" --res-m "$res" \
  --dem data/dem/reachmap.vrt --out "$work/terrain.tif"
gdaldem hillshade -q data/dem/jacksboro_3arcsec.tif "$work/shade.tif"
for f in flat terrain shade; do
  gdal_translate -q -of AAIGrid "$work/$f.tif" "$work/$f.asc"
done
cp data/sites/cumberland.csv "$work/sites.csv"
python="${PYTHON:-.venv/bin/python}"
"$python" scripts/terrain_picture.py "$work" docs/terrain_cumberland.png
echo "wrote docs/terrain_cumberland.png"
