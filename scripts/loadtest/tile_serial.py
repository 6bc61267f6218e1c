#!/usr/bin/env python3
"""One uncached tile at a time over HTTP: the end-to-end time of each against the time the server
spent sampling its field (the tile kernel, `Server-Timing: field`) and encoding it (`encode`).

    tile_serial.py BASE_URL [count=60] [zoom=11]

Walks the same distinct tiles over Europe as scripts/loadtest/tiles.lua (each rendered, none
cached), on one keep-alive connection, and prints one RESULT line of medians and p90s: end to end
(client), field, encode, and the ratio of end to end over field per tile.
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
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 60
    z = int(sys.argv[3]) if len(sys.argv) > 3 else 11
    n = 2**z
    x0, y0 = tile_xy(-10, 60, n)
    x1, y1 = tile_xy(30, 36, n)
    width = x1 - x0 + 1
    conn = http.client.HTTPConnection(base.hostname, base.port, timeout=30)
    rows = []
    # Offset into the walk so a tileload.sh run before this one has not cached these tiles.
    for i in range(5000, 5000 + count):
        x = x0 + i % width
        y = y0 + (i // width) % (y1 - y0 + 1)
        t0 = time.perf_counter()
        conn.request("GET", f"/v1/tiles/c182/calm/{z}/{x}/{y}.png")
        resp = conn.getresponse()
        resp.read()
        total = (time.perf_counter() - t0) * 1e3
        t = timing(resp.getheader("Server-Timing"))
        if resp.status == 200 and "field" in t:
            rows.append((total, t["field"], t["encode"]))
    if not rows:
        sys.exit("no uncached 200 tile with Server-Timing")
    total = [r[0] for r in rows]
    field = [r[1] for r in rows]
    encode = [r[2] for r in rows]
    ratio = [r[0] / r[1] for r in rows if r[1] > 0]
    print(
        f"RESULT mode=serial z={z} tiles={len(rows)} "
        f"end_to_end_p50_ms={statistics.median(total):.2f} end_to_end_p90_ms={pct(total, 0.9):.2f} "
        f"field_p50_ms={statistics.median(field):.2f} encode_p50_ms={statistics.median(encode):.2f} "
        f"ratio_p50={statistics.median(ratio):.2f} ratio_p90={pct(ratio, 0.9):.2f}"
    )


if __name__ == "__main__":
    main()
