#!/usr/bin/env python3
"""The replica topology on loopback, and its measurements (run by scripts/replicas.sh).

PostgreSQL (scripts/pg.sh), two `reachmap serve` replicas A and B on it, nginx in front (Debian's
package, unprivileged with -p DIR): round-robin, idempotent GETs retried on the other replica when
one fails (proxy_next_upstream), tiles cached by nginx honouring the replicas' ETag and
Cache-Control. Then:

  visibility  N site PUTs through A; after each, the time until B's /v1/reach answers with the new
              site, and until B's z11 tile over the new site changes its ETag (p50/p99 of
              each); then B is killed, sites are written through A, B restarted: time until B
              is ready, and whether it answers with them.
  failover    a fixed-rate load through nginx (reach, tiles, site reads, a few PUTs) for D s; one
              replica is kill -9'd at D/3 and restarted at 2D/3: failed client requests (anything
              but 2xx/304, or no answer), acknowledged writes missing afterwards on either replica,
              and the restarted replica's time to ready.
  nginx tiles a tile through nginx: kept by its cache for the replicas' Cache-Control max-age,
              then fetched again; the time until a write shows in it (full run only).
  throughput  wrk on /v1/reach through nginx with two replicas, then with one (the other taken out
              of nginx's upstream), in the same run.

Every check prints one RESULT line; the exit status is 1 if any requirement failed
(visibility of reach answers and of tiles: p99 <= 1 s, none missed; through nginx, a tile
cached and then changed within its max-age + 5 s; zero failed requests, zero lost writes,
ready <= --ready-limit (5 s) after a restart).
"""

import argparse
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEY = "replica-test-key"
FAILURES = []


def result(name, ok, **figures):
    """One RESULT line; a failed requirement is remembered for the exit status."""
    text = " ".join(f"{k}={v}" for k, v in figures.items())
    print(f"RESULT {name} {'ok' if ok else 'FAILED'} {text}", flush=True)
    if not ok:
        FAILURES.append(name)


def request(method, url, body=None, key=None, headers=None, timeout=10.0):
    """(status, headers with lower-case names, body bytes); status 0 when there was no answer."""
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, method=method)
    if data is not None:
        req.add_header("Content-Type", "application/json")
    if key:
        req.add_header("Authorization", f"Bearer {key}")
    for k, v in (headers or {}).items():
        req.add_header(k, v)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, lower_names(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, lower_names(e.headers), e.read()
    except OSError:
        return 0, {}, b""


def lower_names(headers):
    """Header names as the server sent them differ in case (`etag`, not `ETag`): one case."""
    return {k.lower(): v for k, v in headers.items()}


def free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def site_body(source_id, lat, lon):
    """A 1 km paved runway centred on (lat, lon), east-west."""
    d = 0.0045
    return {
        "source_id": source_id,
        "name": f"replica strip {source_id}",
        "kind": "runway",
        "surface": "paved",
        "ends": [
            {"ident": "09", "lat_deg": lat, "lon_deg": lon - d, "elevation_m": 50.0},
            {"ident": "27", "lat_deg": lat, "lon_deg": lon + d, "elevation_m": 50.0},
        ],
    }


def reach_url(base, lat, lon):
    return (
        f"{base}/v1/reach?lat={lat}&lon={lon}&alt_m=600&heading_deg=0"
        "&aircraft=c182&limit=1"
    )


def tile_of(lat, lon, z):
    import math

    n = 2**z
    x = int((lon + 180.0) / 360.0 * n)
    y = int((1.0 - math.asinh(math.tan(math.radians(lat))) / math.pi) / 2.0 * n)
    return z, x, y


class Topology:
    def __init__(self, args):
        self.args = args
        self.work = tempfile.mkdtemp(prefix="reachmap-replicas-")
        # nginx's workers run as `nobody` when it is started as root: they must reach the cache.
        os.chmod(self.work, 0o755)
        self.bin = args.bin
        self.pg_dir = os.path.join(self.work, "pg")
        self.pg_port = free_port()
        self.ports = {"A": free_port(), "B": free_port()}
        self.nginx_port = free_port()
        self.procs = {}
        self.nginx_dir = os.path.join(self.work, "nginx")

    # --- processes -------------------------------------------------------------------------
    def start_pg(self):
        out = subprocess.run(
            [os.path.join(ROOT, "scripts/pg.sh"), "start", self.pg_dir, str(self.pg_port)],
            check=True,
            capture_output=True,
            text=True,
        )
        self.db = out.stdout.strip()

    def stop_pg(self):
        subprocess.run(
            [os.path.join(ROOT, "scripts/pg.sh"), "stop", self.pg_dir], capture_output=True
        )

    def start_replica(self, name):
        env = dict(
            os.environ,
            REACHMAP_DB=self.db,
            REACHMAP_API_KEY=KEY,
            REACHMAP_DATA_DIR=os.path.join(ROOT, "data"),
            REACHMAP_DB_POLL_MS=str(self.args.poll_ms),
            REACHMAP_TRUSTED_PROXIES="127.0.0.1",
            RUST_LOG="warn",
        )
        log = open(os.path.join(self.work, f"replica-{name}.log"), "a")
        started = time.monotonic()
        self.procs[name] = subprocess.Popen(
            [self.bin, "serve", "--bind", f"127.0.0.1:{self.ports[name]}"],
            env=env,
            stdout=log,
            stderr=log,
        )
        return started

    def wait_ready(self, name, started, limit=60.0):
        """Seconds from `started` until /readyz says 200 (None if not within `limit`)."""
        url = f"http://127.0.0.1:{self.ports[name]}/readyz"
        while time.monotonic() - started < limit:
            if request("GET", url, timeout=1.0)[0] == 200:
                return time.monotonic() - started
            time.sleep(0.02)
        return None

    def kill_replica(self, name):
        self.procs[name].send_signal(signal.SIGKILL)
        self.procs[name].wait()

    def write_nginx(self, names):
        for sub in ("cache", "logs", "client_body", "proxy", "fastcgi", "uwsgi", "scgi"):
            os.makedirs(os.path.join(self.nginx_dir, sub), exist_ok=True)
            os.chmod(os.path.join(self.nginx_dir, sub), 0o777)
        template = open(os.path.join(ROOT, "scripts/replicas-nginx.conf")).read()
        servers = "\n".join(
            f"    server 127.0.0.1:{self.ports[n]} max_fails=1 fail_timeout=2s;" for n in names
        )
        conf = (
            template.replace("@UPSTREAMS@", servers)
            .replace("@LISTEN@", f"127.0.0.1:{self.nginx_port}")
            .replace("@DIR@", self.nginx_dir)
        )
        with open(os.path.join(self.nginx_dir, "nginx.conf"), "w") as f:
            f.write(conf)

    def nginx(self, *extra):
        subprocess.run(
            ["nginx", "-p", self.nginx_dir, "-c", os.path.join(self.nginx_dir, "nginx.conf"), *extra],
            check=True,
        )

    def start_nginx(self):
        self.write_nginx(["A", "B"])
        self.nginx()
        self.base = f"http://127.0.0.1:{self.nginx_port}"

    def close(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        if os.path.exists(os.path.join(self.nginx_dir, "nginx.pid")):
            subprocess.run(
                ["nginx", "-p", self.nginx_dir, "-c", os.path.join(self.nginx_dir, "nginx.conf"), "-s", "stop"],
                capture_output=True,
            )
        self.stop_pg()
        if self.args.keep:
            print(f"kept {self.work}")
        else:
            shutil.rmtree(self.work, ignore_errors=True)

    def url(self, name):
        return f"http://127.0.0.1:{self.ports[name]}"


def up(t):
    t.start_pg()
    sites = os.path.join(ROOT, "data/sites/ema.csv")
    subprocess.run(
        [t.bin, "import", "csv", sites, "--db", t.db], check=True, capture_output=True
    )
    starts = {n: t.start_replica(n) for n in ("A", "B")}
    for n, s in starts.items():
        took = t.wait_ready(n, s)
        if took is None:
            sys.exit(f"replica {n} never ready; see {t.work}/replica-{n}.log")
        print(f"replica {n} ready after {took:.2f} s", flush=True)
    t.start_nginx()


def wait_until(check, limit):
    started = time.monotonic()
    while time.monotonic() - started < limit:
        if check():
            return time.monotonic() - started
        time.sleep(0.005)
    return None


def percentiles(latencies):
    """(p50, p99, max) in ms, as text; "inf" without any."""
    if not latencies:
        return "inf", "inf", "inf"
    latencies = sorted(latencies)
    p99 = latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))]
    return tuple(f"{v * 1000:.0f}" for v in (statistics.median(latencies), p99, latencies[-1]))


def visibility(t, writes, limit=5.0):
    """Each write through A, then the time until B answers with it: its /v1/reach, and the z11
    tile over the new site (which holds the site's own reach cone), by its ETag."""
    a, b = t.url("A"), t.url("B")
    lat0, lon0 = 10.0, 20.0  # far from every shipped site: the nearest is the one just written
    latencies, tile_latencies, missed, tiles_missed = [], [], 0, 0
    for i in range(writes):
        lat, lon = lat0 + 0.05 * i, lon0
        sid = f"vis{i}"
        z, x, y = tile_of(lat, lon, 11)
        tile = f"{b}/v1/tiles/c182/calm/{z}/{x}/{y}.png"
        # By ETag (of the tile's pixels): its bytes also change when it is re-encoded smaller.
        status, headers, _ = request("GET", tile, timeout=30)
        before = (status, headers.get("etag"))
        status = request("PUT", f"{a}/v1/sites/api:{sid}", site_body(sid, lat, lon), key=KEY)[0]
        acked = time.monotonic()
        if status not in (200, 201):
            missed += 1
            tiles_missed += 1
            continue
        seen = wait_until(
            lambda: f"api:{sid}".encode() in request("GET", reach_url(b, lat, lon), timeout=5)[2],
            limit,
        )
        if seen is None:
            missed += 1
        else:
            latencies.append(time.monotonic() - acked)

        def tile_changed():
            status, headers, _ = request("GET", tile, timeout=5)
            return status == 200 and (status, headers.get("etag")) != before

        changed = wait_until(tile_changed, limit)
        if changed is None:
            tiles_missed += 1
        else:
            tile_latencies.append(time.monotonic() - acked)
    for name, values, lost in (
        ("visibility_reach", latencies, missed),
        ("visibility_tiles", tile_latencies, tiles_missed),
    ):
        p50, p99, worst = percentiles(values)
        result(
            name,
            lost == 0 and p99 != "inf" and float(p99) <= 1000.0,
            writes=writes,
            missed=lost,
            p50_ms=p50,
            p99_ms=p99,
            max_ms=worst,
        )

    # B away while A takes writes, then back.
    t.kill_replica("B")
    ids = []
    for i in range(5):
        sid = f"away{i}"
        if request("PUT", f"{a}/v1/sites/api:{sid}", site_body(sid, 52.5 - 0.01 * i, 0.3), key=KEY)[0] in (200, 201):
            ids.append(sid)
    started = t.start_replica("B")
    ready = t.wait_ready("B", started, limit=30)
    present = [s for s in ids if request("GET", f"{b}/v1/sites/api:{s}")[0] == 200]
    result(
        "visibility_after_restart",
        ready is not None and ready <= t.args.ready_limit and len(present) == len(ids) == 5,
        written=len(ids),
        present_on_b=len(present),
        ready_s=f"{ready:.2f}" if ready is not None else "never",
    )


def nginx_tiles(t):
    """Through nginx: a tile is kept by its cache (a HIT) for the replicas' Cache-Control max-age,
    then fetched again (revalidated with its ETag); the time until a write through A shows in
    the tile nginx serves (its ETag changes), required within max-age + 5 s."""
    a, b = t.url("A"), t.url("B")
    lat, lon = -10.0, 20.0  # far from every other site written here
    z, x, y = tile_of(lat, lon, 11)
    path = f"/v1/tiles/c182/calm/{z}/{x}/{y}.png"
    request("PUT", f"{a}/v1/sites/api:nginx0", site_body("nginx0", lat, lon), key=KEY)
    wait_until(lambda: request("GET", b + path, timeout=5)[0] == 200, 5.0)
    url = t.base + path
    status, headers, _ = request("GET", url, timeout=30)
    first = headers.get("etag")
    cached = request("GET", url, timeout=30)[1].get("x-cache-status")
    control = headers.get("cache-control", "")
    max_age = next(
        (int(p.split("=")[1]) for p in control.replace(" ", "").split(",") if p.startswith("max-age=")),
        None,
    )
    request("PUT", f"{a}/v1/sites/api:nginx1", site_body("nginx1", lat + 0.02, lon), key=KEY)

    def tile_changed():
        status, headers, _ = request("GET", url, timeout=5)
        return status == 200 and headers.get("etag") != first

    changed = wait_until(tile_changed, (max_age or 0) + 5.0)
    result(
        "visibility_tiles_nginx",
        status == 200 and cached == "HIT" and max_age is not None and changed is not None,
        second_request=cached,
        max_age_s=max_age,
        changed_after_s=f"{changed:.1f}" if changed is not None else "never",
    )


def failover(t, duration, rate):
    """Fixed-rate mixed load through nginx; kill -9 A at duration/3, restart at 2*duration/3."""
    base = t.base
    lat, lon = 52.8854, -1.3281
    z, x, y = tile_of(lat, lon, 8)
    reads = [
        reach_url(base, lat, lon),
        f"{base}/v1/tiles/c182/calm/{z}/{x}/{y}.png",
        f"{base}/v1/sites?bbox=-2,52,0,53.5",
        f"{base}/v1/sites/api:vis0",
    ]
    results = []  # (kind, status, seconds)
    acked = []
    lock = threading.Lock()
    start = time.monotonic()
    n_total = int(duration * rate)

    def one(i):
        kind = i % 20
        if kind == 0:
            sid = f"load{i}"
            status = request(
                "PUT", f"{base}/v1/sites/api:{sid}", site_body(sid, 30.0 + i * 0.001, -40.0), key=KEY
            )[0]
            with lock:
                if status in (200, 201):
                    acked.append(sid)
        else:
            url = reads[kind % len(reads)]
            t0 = time.monotonic()
            status = request("GET", url, timeout=15)[0]
            with lock:
                results.append((url, status, time.monotonic() - t0))
            return
        with lock:
            results.append(("PUT", status, 0.0))

    events = {}

    def chaos():
        time.sleep(duration / 3)
        t.kill_replica("A")
        events["killed"] = time.monotonic() - start
        time.sleep(duration / 3)
        s = t.start_replica("A")
        events["restarted"] = time.monotonic() - start
        events["ready_s"] = t.wait_ready("A", s, limit=30)

    threads = []
    c = threading.Thread(target=chaos)
    c.start()
    for i in range(n_total):
        due = start + i / rate
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        th = threading.Thread(target=one, args=(i,))
        th.start()
        threads.append(th)
    for th in threads:
        th.join()
    c.join()
    failed = [(k, s) for (k, s, _) in results if s not in (200, 201, 304)]
    time.sleep(1.0)
    lost = [
        sid
        for sid in acked
        for name in ("A", "B")
        if request("GET", f"{t.url(name)}/v1/sites/api:{sid}")[0] != 200
    ]
    ready = events.get("ready_s")
    result(
        "failover",
        not failed and not lost and ready is not None and ready <= t.args.ready_limit,
        requests=len(results),
        rate_per_s=rate,
        duration_s=duration,
        failed=len(failed),
        writes_acked=len(acked),
        writes_lost=len(lost),
        killed_at_s=f"{events.get('killed', 0):.1f}",
        restart_ready_s=f"{ready:.2f}" if ready is not None else "never",
    )
    for k, s in failed[:5]:
        print(f"  failed: {s} {k}")


def throughput(t, seconds, connections):
    if shutil.which("wrk") is None:
        result("throughput", False, reason="wrk not installed (scripts/setup.sh)")
        return
    url = reach_url(t.base, 52.8854, -1.3281)

    def wrk():
        out = subprocess.run(
            ["wrk", "-t2", f"-c{connections}", f"-d{seconds}s", "--latency", url],
            capture_output=True,
            text=True,
        ).stdout
        rps = next((l.split()[1] for l in out.splitlines() if l.startswith("Requests/sec")), "?")
        p99 = next((l.split()[1] for l in out.splitlines() if l.strip().startswith("99%")), "?")
        errors = next((l.strip() for l in out.splitlines() if "Non-2xx" in l or "errors" in l), "none")
        return rps, p99, errors

    two = wrk()
    t.write_nginx(["A"])
    t.nginx("-s", "reload")
    time.sleep(1.0)
    one = wrk()
    t.write_nginx(["A", "B"])
    t.nginx("-s", "reload")
    result("throughput_two_replicas", True, req_per_s=two[0], p99=two[1], errors=two[2].replace(" ", "_"))
    result("throughput_one_replica", True, req_per_s=one[0], p99=one[1], errors=one[2].replace(" ", "_"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(ROOT, "target/debug/reachmap"))
    p.add_argument("--writes", type=int, default=100)
    p.add_argument("--duration", type=float, default=30.0)
    p.add_argument("--rate", type=float, default=20.0)
    p.add_argument("--wrk-seconds", type=int, default=10)
    p.add_argument("--wrk-connections", type=int, default=16)
    p.add_argument("--poll-ms", type=int, default=2000)
    p.add_argument("--ready-limit", type=float, default=5.0, help="seconds a restarted replica may take to be ready")
    p.add_argument("--quick", action="store_true", help="the CI version: 20 writes, 9 s of load, no wrk")
    p.add_argument("--keep", action="store_true", help="keep the work directory (logs)")
    args = p.parse_args()
    if args.quick:
        args.writes, args.duration = 20, 9.0
    t = Topology(args)
    try:
        up(t)
        visibility(t, args.writes)
        if not args.quick:
            nginx_tiles(t)
        failover(t, args.duration, args.rate)
        if not args.quick:
            throughput(t, args.wrk_seconds, args.wrk_connections)
    finally:
        t.close()
    if FAILURES:
        sys.exit(f"failed: {', '.join(FAILURES)}")


if __name__ == "__main__":
    main()
