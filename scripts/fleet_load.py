#!/usr/bin/env python3
"""Load test of the live fleet, self-contained and bounded in time: starts `reachmap serve` on a
free loopback port (the shipped OurAirports catalogue imported into a temporary database, the
shipped DEM, a random write key), opens K event streams (`GET /v1/fleet/stream`, standing in for
K dashboards), flies N simulated aircraft reporting every second (`reachmap fleet simulate`) for
the given time, then stops everything and prints one JSON object:

- server CPU from /proc/PID/stat (user + system) over the simulation, as a share of one core and
  of all the machine's cores, and the busiest one-second share seen; the machine's own busy share
  (/proc/stat) and what the simulator and this script used of it, so the rest is the machine's
  other work;
- SSE delivery latency, p50 / p99 / max over every client: from a report's `time` (stamped by the
  simulator just before its PUT) to the client reading the first event that carries that report,
  and to the first event that carries the reach computed for it (the server computes a vehicle's
  reach at most once per `fleet_min_interval_ms`, so later reports can fold into one computation);
- dropped updates: the events each stream says it missed (`lagged`), and the accepted reports a
  client never saw at all;
- refused reports (the simulator's 4xx/5xx answers) and failed ones (no answer).

    python3 scripts/fleet_load.py --bin /tmp/reachmap-release-main --vehicles 200 --clients 2 --seconds 60

Everything listens on and connects to 127.0.0.1 only; every wait is bounded; the server is sent
SIGTERM at the end (and killed if it has not exited 10 s later). The clock is the machine's
(clients, simulator and server on one host).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TICK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def machine_busy() -> tuple[float, float]:
    """(busy, total) CPU seconds of the whole machine so far (/proc/stat, every core)."""
    v = [int(x) for x in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = v[3] + v[4]  # idle + iowait
    return (sum(v[:8]) - idle) / TICK, sum(v[:8]) / TICK


def free_port() -> int:
    """A free TCP port on 127.0.0.1 (never 18080, kept for others)."""
    while True:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        if port != 18080:
            return port


def parse_time(t: str) -> float:
    """Unix seconds of the server's RFC 3339 UTC echo (`2026-12-17T15:04:05.250Z`)."""
    return datetime.fromisoformat(t.replace("Z", "+00:00")).timestamp()


class Client(threading.Thread):
    """One dashboard's event stream: latencies of first sight and of the reach, missed events."""

    def __init__(self, port: int, prefix: str):
        super().__init__(daemon=True)
        self.port, self.prefix = port, prefix
        self.sock: socket.socket | None = None
        self.connected = threading.Event()
        self.position_ms: list[float] = []
        self.reach_ms: list[float] = []
        self.missed = 0
        self.events = 0
        self.seen: set[tuple[str, str]] = set()
        self.reached: set[tuple[str, str]] = set()
        self.error: str | None = None

    def stop(self) -> None:
        if self.sock:
            try:
                self.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def run(self) -> None:
        try:
            self.sock = socket.create_connection(("127.0.0.1", self.port), timeout=30)
            self.sock.sendall(b"GET /v1/fleet/stream HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                              b"Accept: text/event-stream\r\n\r\n")
            self.sock.settimeout(None)  # ended by stop(), not by a timeout
            self.read(self.sock.makefile("rb"))
        except OSError as e:
            self.error = str(e)

    def read(self, f) -> None:
        head = f.readline()
        if b" 200 " not in head:
            self.error = f"stream answered {head!r}"
            return
        chunked = False
        while (line := f.readline().strip()):
            chunked |= line.lower() == b"transfer-encoding: chunked"
        self.connected.set()
        buf, name, data = b"", "", []
        while True:
            if chunked:
                size = f.readline()
                if not size:
                    return
                n = int(size.strip() or b"0", 16)
                if n == 0:
                    return
                piece = f.read(n + 2)[:-2]
            else:
                piece = f.read1(65536)
            if not piece:
                return
            now = time.time()
            buf += piece
            *lines, buf = buf.split(b"\n")
            for raw in lines:
                line = raw.decode().rstrip("\r")
                if line.startswith("event:"):
                    name = line[6:].strip()
                elif line.startswith("data:"):
                    data.append(line[5:].lstrip())
                elif line == "" and data:
                    self.handle(name, json.loads("".join(data)), now)
                    name, data = "", []

    def handle(self, name: str, d: dict, now: float) -> None:
        self.events += 1
        if name == "lagged":
            self.missed += d["missed"]
            return
        if name != "vehicle" or not d["id"].startswith(self.prefix):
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


def pct(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    v = sorted(values)
    at = lambda p: round(v[min(len(v) - 1, int(round((len(v) - 1) * p)))], 1)
    return {"n": len(v), "p50": at(0.5), "p99": at(0.99), "max": at(1.0)}


def wait_ready(port: int, server: subprocess.Popen, within_s: float) -> None:
    until = time.time() + within_s
    while time.time() < until:
        if server.poll() is not None:
            raise SystemExit(f"fleet_load: the server exited ({server.returncode}) before it was ready")
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            pass
        time.sleep(0.3)
    raise SystemExit(f"fleet_load: the server was not ready within {within_s} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=str(ROOT / "target/debug/reachmap"), help="the reachmap binary")
    ap.add_argument("--vehicles", type=int, default=200)
    ap.add_argument("--clients", type=int, default=2, help="event streams (dashboards)")
    ap.add_argument("--seconds", type=int, default=60, help="how long the aircraft report (1 ..= 3600)")
    ap.add_argument("--interval-ms", type=int, default=1000, help="time between two reports of one aircraft")
    ap.add_argument("--threads", type=int, default=8, help="simulator threads sending the reports")
    ap.add_argument("--dem", default=str(ROOT / "data/dem/reachmap.vrt"), help="DEM, or '' for none")
    ap.add_argument("--db", help="an existing catalogue database (default: import the shipped OurAirports)")
    a = ap.parse_args()
    if not 1 <= a.seconds <= 3600:
        raise SystemExit("fleet_load: --seconds: allowed 1 ..= 3600")
    work = tempfile.TemporaryDirectory(prefix="fleet_load-")
    db = a.db or os.path.join(work.name, "catalogue.db")
    if not a.db:
        cmd = [a.bin, "import", "ourairports", str(ROOT / "data/ourairports/airports.csv.gz"),
               str(ROOT / "data/ourairports/runways.csv.gz"), "--db", db]
        if a.dem:
            cmd += ["--dem", a.dem]
        subprocess.run(cmd, check=True, capture_output=True, timeout=600)
    port, key, prefix = free_port(), secrets.token_hex(16), "LOAD-"
    env = dict(os.environ, REACHMAP_API_KEY=key)
    cmd = [a.bin, "serve", "--bind", f"127.0.0.1:{port}", "--db", db]
    if a.dem:
        cmd += ["--dem", a.dem]
    log = open(os.path.join(work.name, "serve.log"), "wb")
    server = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    clients = [Client(port, prefix) for _ in range(a.clients)]
    try:
        wait_ready(port, server, 120)
        for c in clients:
            c.start()
        for c in clients:
            if not c.connected.wait(30):
                raise SystemExit(f"fleet_load: a stream did not open: {c.error}")
        load0 = os.getloadavg()
        # The busiest second of the server, sampled while the simulator runs.
        peak = [0.0]
        done = threading.Event()

        def sample() -> None:
            last, at = cpu_seconds(server.pid), time.time()
            while not done.wait(1.0):
                now_cpu, now = cpu_seconds(server.pid), time.time()
                peak[0] = max(peak[0], (now_cpu - last) / (now - at))
                last, at = now_cpu, now

        sampler = threading.Thread(target=sample, daemon=True)
        cpu0, (busy0, total0), t0 = cpu_seconds(server.pid), machine_busy(), time.time()
        own0 = time.process_time()
        children0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        sampler.start()
        sim = subprocess.run(
            [a.bin, "fleet", "simulate", "--server", f"http://127.0.0.1:{port}",
             "--vehicles", str(a.vehicles), "--interval-ms", str(a.interval_ms),
             "--duration-s", str(a.seconds), "--threads", str(a.threads), "--id-prefix", prefix],
            capture_output=True, text=True, check=False, env=env, timeout=a.seconds + 120,
        )
        cpu1, (busy1, total1), t1 = cpu_seconds(server.pid), machine_busy(), time.time()
        own1 = time.process_time()
        children1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        done.set()
        # The last reports' events and reaches: a few seconds to arrive.
        time.sleep(3)
    finally:
        for c in clients:
            c.stop()
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(10)
    for c in clients:
        c.join(timeout=10)
    wall = t1 - t0
    cores = os.cpu_count() or 1
    sim_cpu = (children1.ru_utime + children1.ru_stime) - (children0.ru_utime + children0.ru_stime)
    summary = json.loads(sim.stdout.strip().splitlines()[-1]) if sim.stdout.strip() else {}
    accepted = summary.get("ok", 0)
    out = {
        "binary": a.bin,
        "vehicles": a.vehicles,
        "interval_ms": a.interval_ms,
        "clients": a.clients,
        "dem": a.dem or None,
        "seconds": round(wall, 1),
        "cores": cores,
        "load_average_before": [round(x, 2) for x in load0],
        "server_cpu_share_of_one_core": round((cpu1 - cpu0) / wall, 3),
        "server_cpu_share_of_all_cores": round((cpu1 - cpu0) / wall / cores, 3),
        "server_cpu_busiest_second_of_one_core": round(peak[0], 3),
        "machine_busy_share_of_all_cores": round((busy1 - busy0) / (total1 - total0), 3),
        "simulator_cpu_share_of_one_core": round(sim_cpu / wall, 3),
        "this_script_cpu_share_of_one_core": round((own1 - own0) / wall, 3),
        "reports": {k: summary.get(k) for k in ("sent", "ok", "refused", "failed")},
        "put_latency_ms": summary.get("latency_ms"),
        "first_problem": summary.get("first_problem") or (sim.stderr.strip() or None),
        "sse_report_latency_ms": pct([x for c in clients for x in c.position_ms]),
        "sse_reach_latency_ms": pct([x for c in clients for x in c.reach_ms]),
        "events_read": [c.events for c in clients],
        "lagged_missed_events": [c.missed for c in clients],
        "accepted_reports_never_delivered": [accepted - len(c.seen) for c in clients],
        "reports_with_their_own_reach": [len(c.reached) for c in clients],
        "stream_errors": [c.error for c in clients if c.error],
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
