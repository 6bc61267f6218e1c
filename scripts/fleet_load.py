#!/usr/bin/env python3
"""Load test of the live fleet: N simulated aircraft reporting every second to a running
`reachmap serve` (through `reachmap fleet simulate`) while K dashboards' event streams are read,
for a fixed time. Prints one JSON object:

- server CPU: the server process's user + system time over the run, as a share of one core
  (from /proc/PID/stat);
- SSE delivery latency of each report, p50 / p99 / max over every client: from the report's
  `time` (stamped by the simulator just before its PUT) to the client reading the event that
  carries it, and the same to the event that carries the reach computed for it;
- dropped updates: the events the clients were told they missed (`lagged`);
- the simulator's own summary (reports sent, refused, PUT latency).

    REACHMAP_API_KEY=KEY python3 scripts/fleet_load.py --server http://127.0.0.1:8080 \\
        --pid SERVER_PID --vehicles 200 --clients 2 --seconds 60

The clock is the machine's (client, simulator and server on one host).
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlparse

ROOT = Path(__file__).resolve().parent.parent


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Client(threading.Thread):
    """One dashboard's event stream: latencies of first sight and of the reach, missed events."""

    def __init__(self, server: str, until: float):
        super().__init__(daemon=True)
        self.server, self.until = urlparse(server), until
        self.position_ms: list[float] = []
        self.reach_ms: list[float] = []
        self.missed = 0
        self.events = 0
        self.seen: set[tuple[str, str]] = set()
        self.reached: set[tuple[str, str]] = set()

    def run(self) -> None:
        conn = http.client.HTTPConnection(self.server.hostname, self.server.port, timeout=30)
        conn.request("GET", "/v1/fleet/stream")
        resp = conn.getresponse()
        name, data = "", []
        while time.time() < self.until:
            line = resp.readline()
            if not line:
                break
            now = time.time()
            line = line.decode().rstrip("\r\n")
            if line.startswith("event:"):
                name = line[6:].strip()
            elif line.startswith("data:"):
                data.append(line[5:].lstrip())
            elif line == "" and data:
                self.handle(name, json.loads("".join(data)), now)
                name, data = "", []
        conn.close()

    def handle(self, name: str, d: dict, now: float) -> None:
        self.events += 1
        if name == "lagged":
            self.missed += d["missed"]
            return
        if name != "vehicle":
            return
        t = d["report"]["time"]
        key = (d["id"], t)
        sent = parse_time(t)
        if key not in self.seen:
            self.seen.add(key)
            self.position_ms.append((now - sent) * 1000)
        reach = d.get("reach")
        if reach and reach["current"] and key not in self.reached:
            self.reached.add(key)
            self.reach_ms.append((now - sent) * 1000)


def parse_time(t: str) -> float:
    """Unix seconds of the server's RFC 3339 UTC echo (`2026-12-17T15:04:05.250Z`)."""
    from datetime import datetime

    return datetime.fromisoformat(t.replace("Z", "+00:00")).timestamp()


def pct(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    v = sorted(values)
    at = lambda p: round(v[min(len(v) - 1, int(round((len(v) - 1) * p)))], 1)
    return {"n": len(v), "p50": at(0.5), "p99": at(0.99), "max": at(1.0)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", default="http://127.0.0.1:8080")
    ap.add_argument("--pid", type=int, required=True, help="the server's process id")
    ap.add_argument("--vehicles", type=int, default=200)
    ap.add_argument("--clients", type=int, default=2)
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--binary", default=str(ROOT / "target/debug/reachmap"))
    ap.add_argument("--threads", type=int, default=8)
    a = ap.parse_args()
    until = time.time() + a.seconds + 3
    clients = [Client(a.server, until) for _ in range(a.clients)]
    for c in clients:
        c.start()
    time.sleep(1)
    cpu0, t0 = cpu_seconds(a.pid), time.time()
    sim = subprocess.run(
        [a.binary, "fleet", "simulate", "--server", a.server, "--vehicles", str(a.vehicles),
         "--duration-s", str(a.seconds), "--threads", str(a.threads), "--id-prefix", "LOAD-"],
        capture_output=True, text=True, check=False,
    )
    cpu1, t1 = cpu_seconds(a.pid), time.time()
    for c in clients:
        c.join(timeout=10)
    out = {
        "vehicles": a.vehicles,
        "clients": a.clients,
        "seconds": round(t1 - t0, 1),
        "server_cpu_share_of_one_core": round((cpu1 - cpu0) / (t1 - t0), 3),
        "sse_position_latency_ms": pct([x for c in clients for x in c.position_ms]),
        "sse_reach_latency_ms": pct([x for c in clients for x in c.reach_ms]),
        "events_read": [c.events for c in clients],
        "dropped_updates": [c.missed for c in clients],
        "simulator": json.loads(sim.stdout.strip().splitlines()[-1]) if sim.stdout.strip() else sim.stderr,
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    sys.exit(main())
