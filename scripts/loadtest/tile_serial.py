#!/usr/bin/env python3
"""One uncached tile at a time over HTTP: the end-to-end time of each against the time the server
spent sampling its field (the tile kernel, `Server-Timing: field`), encoding it (`encode`) and
waiting for a solver thread (`wait`).

    tile_serial.py BASE_URL [count=64] [zoom=10] [lat=52.87] [lon=-1.1] [format=png]

Asks the `count` distinct tiles of c182/calm (format `png` for colour, `terrarium.png` or
`terrainrgb.png`) nearest the tile containing (lat, lon) (by
default the East Midlands tile of `cargo bench --bench tiles`, in the densest part of the shipped
catalogue), each rendered, none cached (run it on a fresh server), on one keep-alive connection,
and prints one RESULT line of medians and p90s: end to end (client), wait, field, encode, what is
left (HTTP, routing, the client), and the ratio of end to end over field per tile.
"""
import http.client
import math
import statistics
import sys
import time
import urllib.parse


def tile_xy(lon, lat, n):
    x = math.floor((lon + 180) / 360 * n)
    r = math.radians(lat)
    y = math.floor((1 - math.log(math.tan(r) + 1 / math.cos(r)) / math.pi) / 2 * n)
    return x, y


def timing(header):
    out = {}
    for part in (header or "").split(","):
        name, _, rest = part.strip().partition(";")
        for kv in rest.split(";"):
            k, _, v = kv.strip().partition("=")
            if k == "dur":
                out[name] = float(v)
    return out


def pct(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))]


def main():
    base = urllib.parse.urlsplit(sys.argv[1])
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 64
    z = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    lat = float(sys.argv[4]) if len(sys.argv) > 4 else 52.87
    lon = float(sys.argv[5]) if len(sys.argv) > 5 else -1.1
    fmt = sys.argv[6] if len(sys.argv) > 6 else "png"
    cx, cy = tile_xy(lon, lat, 2**z)
    side = math.ceil(math.sqrt(count)) | 1
    block = [(cx + dx, cy + dy) for dx in range(-side, side + 1) for dy in range(-side, side + 1)]
    block.sort(key=lambda t: (t[0] - cx) ** 2 + (t[1] - cy) ** 2)
    conn = http.client.HTTPConnection(base.hostname, base.port, timeout=30)
    rows = []
    for x, y in block[:count]:
        t0 = time.perf_counter()
        conn.request("GET", f"/v1/tiles/c182/calm/{z}/{x}/{y}.{fmt}")
        resp = conn.getresponse()
        resp.read()
        total = (time.perf_counter() - t0) * 1e3
        t = timing(resp.getheader("Server-Timing"))
        if resp.status == 200 and "field" in t:
            rows.append((total, t["wait"], t["field"], t["encode"]))
    if not rows:
        sys.exit("no uncached 200 tile with Server-Timing")
    col = lambda i: [r[i] for r in rows]  # noqa: E731
    rest = [r[0] - r[1] - r[2] - r[3] for r in rows]
    ratio = [r[0] / r[2] for r in rows if r[2] > 0]
    med = statistics.median
    print(
        f"RESULT mode=serial format={fmt} z={z} tiles={len(rows)} "
        f"end_to_end_p50_ms={med(col(0)):.2f} end_to_end_p90_ms={pct(col(0), 0.9):.2f} "
        f"wait_p50_ms={med(col(1)):.2f} field_p50_ms={med(col(2)):.2f} "
        f"encode_p50_ms={med(col(3)):.2f} rest_p50_ms={med(rest):.2f} "
        f"ratio_p50={med(ratio):.2f} ratio_p90={pct(ratio, 0.9):.2f}"
    )


if __name__ == "__main__":
    main()
