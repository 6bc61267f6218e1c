#!/usr/bin/env python3
"""One slow client of scripts/loadtest.sh: repeats one query on one keep-alive connection, the
next as soon as the last is answered, while FLAG exists; one line `status seconds` per answer
into OUT. A process per request (curl) cost its client ~9 ms of CPU, ten times what the server
spends refusing the query, and that CPU came off the two cores the server is measured on."""
import http.client
import os
import sys
import time
from urllib.parse import urlsplit


def main() -> None:
    base, path, out, flag = sys.argv[1:5]
    url = urlsplit(base)
    conn = http.client.HTTPConnection(url.hostname, url.port, timeout=30)
    with open(out, "a", buffering=1) as f:
        while os.path.exists(flag):
            t0 = time.monotonic()
            try:
                conn.request("GET", path)
                r = conn.getresponse()
                r.read()
                status = r.status
            except (OSError, http.client.HTTPException):
                conn.close()
                conn = http.client.HTTPConnection(url.hostname, url.port, timeout=30)
                status = 0
            f.write(f"{status} {time.monotonic() - t0:.6f}\n")


if __name__ == "__main__":
    main()
