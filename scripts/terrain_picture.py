"""Draw docs/terrain_cumberland.png: the reachable height over the Cumberland Mountains without and
with the terrain check, side by side over a hillshade of the DEM, with the landing sites.

Inputs are the binary's own rasters, converted to ASCII grids by scripts/terrain_picture.sh:
    flat.asc, terrain.asc  (reachmap raster without and with --dem)
    shade.asc              (gdaldem hillshade of the DEM on the same grid)
    sites.csv              (data/sites/cumberland.csv)
Usage: python scripts/terrain_picture.py WORKDIR OUT.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def read_asc(path):
    """An Arc/Info ASCII grid: its values (nodata as NaN) and its extent (W, E, S, N)."""
    header = {}
    with open(path) as f:
        lines = f.read().splitlines()
    body = 0
    while lines[body].split()[0][0].isalpha():
        k, v = lines[body].split()
        header[k.lower()] = float(v)
        body += 1
    data = np.array([[float(v) for v in line.split()] for line in lines[body:] if line.strip()])
    nodata = header.get("nodata_value", -9999.0)
    data = np.where(data == nodata, np.nan, data)
    dx = header.get("cellsize", header.get("dx"))
    dy = header.get("cellsize", header.get("dy"))
    ny, nx = data.shape
    x0, y0 = header["xllcorner"], header["yllcorner"]
    return data, (x0, x0 + nx * dx, y0, y0 + ny * dy)


def main(work, out):
    flat, extent = read_asc(f"{work}/flat.asc")
    terrain, _ = read_asc(f"{work}/terrain.asc")
    shade, shade_extent = read_asc(f"{work}/shade.asc")
    sites = []
    with open(f"{work}/sites.csv") as f:
        for row in csv.DictReader(f):
            lat = (float(row["lat1"]) + float(row["lat2"])) / 2
            lon = (float(row["lon1"]) + float(row["lon2"])) / 2
            sites.append((row["id"].split("-")[0], lat, lon))
    lo = np.nanmin(flat)
    hi = np.nanmax(terrain)
    levels = np.arange(np.floor(lo / 100) * 100, hi + 100, 100)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.6), constrained_layout=True)
    panels = [
        (flat, "terrain off (flat earth)"),
        (terrain, "terrain on: 150 m en route, 50 m in the circuit"),
        (terrain - flat, "raised by the terrain (m)"),
    ]
    for ax, (field, title) in zip(axes, panels):
        ax.imshow(shade, extent=shade_extent, cmap="gray", vmin=0, vmax=255)
        if field is panels[2][0]:
            im = ax.imshow(field, extent=extent, cmap="magma_r", alpha=0.65, vmin=0)
            label = "m"
        else:
            im = ax.imshow(field, extent=extent, cmap="viridis", alpha=0.55, vmin=lo, vmax=hi)
            ax.contour(field, levels=levels, extent=extent, origin="upper", colors="white",
                       linewidths=0.5)
            label = "reachable height, m AMSL"
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
        for name, lat, lon in sites:
            if extent[0] <= lon <= extent[1] and extent[2] <= lat <= extent[3]:
                ax.plot(lon, lat, "r^", markersize=8, markeredgecolor="black")
                ax.annotate(name, (lon, lat), xytext=(4, 4), textcoords="offset points",
                            color="red", fontsize=9, weight="bold")
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_title(title)
        ax.set_xlabel("longitude")
    axes[0].set_ylabel("latitude")
    fig.suptitle("C182, calm air: lowest altitude from which a site of data/sites/cumberland.csv "
                 "is reached, over the 3\u2033 Cumberland Mountains DEM")
    fig.savefig(out, dpi=90)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
