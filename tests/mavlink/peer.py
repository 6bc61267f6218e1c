#!/usr/bin/env python3
"""A MAVLink vehicle for tests/mavlink.rs, written with pymavlink (an independent MAVLink
implementation): it streams telemetry for the vehicles it is told about and answers the
mission-upload protocol for rally points like an autopilot (MISSION_COUNT -> MISSION_REQUEST_INT
for each item -> MISSION_ACK).

Commands arrive as JSON lines on stdin, events leave as JSON lines on stdout (times are
time.monotonic() seconds):

  {"cmd": "state", "sysid": 1, "lat_e7": .., "lon_e7": .., "alt_mm": .., "hdg_cdeg": ..,
   "wind_from": 270.0, "wind_speed": 5.0, "airspeed": 45.0}   stream this state (5 Hz;
   "position": false streams it without GLOBAL_POSITION_INT)
   "params": {"ENGOUT_GLIDE_SPD": 52.0} is optional: the parameters PARAM_REQUEST_READ is
   answered for (PARAM_VALUE, REAL32); any other read goes unanswered, as for an unknown name
  {"cmd": "stop_position", "sysid": 1}      stop GLOBAL_POSITION_INT (heartbeat and wind go on)
  {"cmd": "hl2", "sysid": 1, "engine": true}  one HIGH_LATENCY2 of the state -> "hl2_sent"
  {"cmd": "malformed"}                       noise, a bad-CRC frame and a truncated frame
  {"cmd": "unknown_system", "sysid": 42}     a position from a system that sent no heartbeat
  {"cmd": "drop", "seconds": 4}              close the socket, reopen a new one after a while
  {"cmd": "quit"}

Events: "ready", "count" (a MISSION_COUNT), "rally" (an upload completed and acknowledged:
its items), "statustext", "hl2_sent", "reopened", "param_read" (a PARAM_REQUEST_READ: its
param_id, and whether it was answered).
"""

import argparse
import json
import os
import socket
import sys
import threading
import time

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import ardupilotmega as mav  # noqa: E402

RALLY = mav.MAV_MISSION_TYPE_RALLY


def emit(**event):
    event["t"] = time.monotonic()
    sys.stdout.write(json.dumps(event) + "\n")
    sys.stdout.flush()


class Link:
    """A UDP socket to the bridge; `reopen` makes a new one (a new source port)."""

    def __init__(self, addr):
        self.addr = addr
        self.lock = threading.Lock()
        self.sock = None
        self.open()

    def open(self):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.1)
        self.sock = s

    def write(self, data):
        with self.lock:
            if self.sock is not None:
                self.sock.sendto(bytes(data), self.addr)

    def close(self):
        with self.lock:
            if self.sock is not None:
                self.sock.close()
                self.sock = None


class Vehicle:
    """One system id's MAVLink encoder, state and rally upload in progress."""

    def __init__(self, link, sysid):
        self.mav = mav.MAVLink(link, srcSystem=sysid, srcComponent=1)
        self.sysid = sysid
        self.state = None
        self.position = True
        self.upload = None  # (bridge sysid, bridge compid, count, items)
        self.params = {}  # name -> value answered to PARAM_REQUEST_READ


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--udp", required=True, help="HOST:PORT of the bridge's udpin")
    args = ap.parse_args()
    host, port = args.udp.rsplit(":", 1)
    link = Link((host, int(port)))
    vehicles = {}
    lock = threading.Lock()
    stop = threading.Event()

    def vehicle(sysid):
        if sysid not in vehicles:
            vehicles[sysid] = Vehicle(link, sysid)
        return vehicles[sysid]

    def telemetry():
        n = 0
        while not stop.is_set():
            with lock:
                for v in vehicles.values():
                    s = v.state
                    if s is None:
                        continue
                    if n % 5 == 0:
                        v.mav.heartbeat_send(mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, mav.MAV_STATE_ACTIVE)
                    if v.position:
                        v.mav.global_position_int_send(0, s["lat_e7"], s["lon_e7"], s["alt_mm"], s["alt_mm"] - 93000, 0, 0, 0, s["hdg_cdeg"])
                    v.mav.vfr_hud_send(s["airspeed"], s["airspeed"], s["hdg_cdeg"] // 100, 0, s["alt_mm"] / 1000.0, -3.0)
                    v.mav.wind_send(s["wind_from"], s["wind_speed"], 0.0)
            n += 1
            time.sleep(0.2)

    def commands():
        for line in sys.stdin:
            c = json.loads(line)
            cmd = c["cmd"]
            with lock:
                if cmd == "state":
                    v = vehicle(c["sysid"])
                    v.state = c
                    v.position = c.get("position", True)
                    v.params = c.get("params", v.params)
                elif cmd == "stop_position":
                    vehicle(c["sysid"]).position = False
                elif cmd == "hl2":
                    v = vehicle(c["sysid"])
                    s = v.state
                    flags = mav.HL_FAILURE_FLAG_ENGINE if c.get("engine") else 0
                    v.mav.high_latency2_send(
                        0, mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0,
                        s["lat_e7"], s["lon_e7"], s["alt_mm"] // 1000, 0,
                        (s["hdg_cdeg"] // 200) % 180, 0, 0, 0,
                        int(s["airspeed"] * 5), 0, 0, int(s["wind_speed"] * 5),
                        int(s["wind_from"] // 2) % 180, 0, 0, 0, 0, 0, 0, flags, 0, 0, 0)
                    emit(event="hl2_sent", sysid=v.sysid, engine=bool(flags))
                elif cmd == "malformed":
                    v = vehicle(1)
                    good = v.mav.heartbeat_encode(mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, mav.MAV_STATE_ACTIVE).pack(v.mav)
                    bad_crc = bytearray(good)
                    bad_crc[-1] ^= 0xFF
                    link.write(b"\x00\x01 not mavlink at all \x02")
                    link.write(bad_crc)
                    link.write(good[: len(good) - 4])
                elif cmd == "unknown_system":
                    stranger = mav.MAVLink(link, srcSystem=c["sysid"], srcComponent=1)
                    s = vehicle(1).state
                    for _ in range(3):
                        stranger.global_position_int_send(0, s["lat_e7"], s["lon_e7"], s["alt_mm"], 0, 0, 0, 0, s["hdg_cdeg"])
                elif cmd == "drop":
                    link.close()
                    seconds = c["seconds"]
            if cmd == "drop":
                time.sleep(seconds)
                with lock:
                    link.open()
                emit(event="reopened")
            if cmd == "quit":
                break
        stop.set()

    parser = mav.MAVLink(None)
    parser.robust_parsing = True

    def on_message(m):
        t = m.get_type()
        if t == "STATUSTEXT":
            emit(event="statustext", severity=m.severity, text=m.text)
            return
        target = getattr(m, "target_system", None)
        v = vehicles.get(target)
        if v is None:
            if t == "MISSION_COUNT":
                emit(event="count_for_unknown", target=target)
            return
        src_sys, src_comp = m.get_srcSystem(), m.get_srcComponent()
        if t == "PARAM_REQUEST_READ":
            name = m.param_id.rstrip("\x00")
            answered = name in v.params
            if answered:
                v.mav.param_value_send(name.encode(), v.params[name], mav.MAV_PARAM_TYPE_REAL32, len(v.params), list(v.params).index(name))
            emit(event="param_read", sysid=v.sysid, param_id=name, answered=answered)
            return
        if t == "MISSION_COUNT" and m.mission_type == RALLY:
            emit(event="count", sysid=v.sysid, count=m.count)
            v.upload = (src_sys, src_comp, m.count, [])
            if m.count == 0:
                v.mav.mission_ack_send(src_sys, src_comp, mav.MAV_MISSION_ACCEPTED, RALLY)
                emit(event="rally", sysid=v.sysid, points=[])
                v.upload = None
            else:
                v.mav.mission_request_int_send(src_sys, src_comp, 0, RALLY)
        elif t == "MISSION_ITEM_INT" and m.mission_type == RALLY and v.upload is not None:
            bsys, bcomp, count, items = v.upload
            if m.seq != len(items):
                v.mav.mission_request_int_send(bsys, bcomp, len(items), RALLY)
                return
            items.append([m.x, m.y, m.z, m.frame, m.command])
            if len(items) < count:
                v.mav.mission_request_int_send(bsys, bcomp, len(items), RALLY)
            else:
                v.mav.mission_ack_send(bsys, bcomp, mav.MAV_MISSION_ACCEPTED, RALLY)
                emit(event="rally", sysid=v.sysid, points=items)
                v.upload = None

    threading.Thread(target=telemetry, daemon=True).start()
    threading.Thread(target=commands, daemon=True).start()
    emit(event="ready")
    while not stop.is_set():
        with link.lock:
            sock = link.sock
        if sock is None:
            time.sleep(0.05)
            continue
        try:
            data = sock.recv(65536)
        except (socket.timeout, OSError):
            continue
        msgs = parser.parse_buffer(data) or []
        with lock:
            for m in msgs:
                if m.get_type() != "BAD_DATA":
                    on_message(m)


if __name__ == "__main__":
    main()
