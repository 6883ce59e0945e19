#!/usr/bin/env python3
"""What connections that never read cost the others: status latency and steps/s.

    bench/stalled_readers.py RHEOD [RHEOD2 ...] [n=100] [secs=4] [stalled=3] [period=0.02]

For each daemon binary given: a fresh daemon, a sample of n disks running forever, and a
probe connection that sends `status` every `period` seconds and times each reply.  The
probe runs `secs` seconds with no other connection, then `secs` seconds with `stalled`
connections subscribed every=1 to stress, energy and control that never read (their receive
buffers are made small, so their queues fill at once).  Prints one line per binary and
phase: status latency median and p90 (ms), steps/s (from the steps the status replies
report over the phase's wall time), and the probe's replies.  Run the binaries one after
the other in the same invocation, so they see the same machine load.  Not a test: numbers,
side by side."""
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time


def kv(line, key):
    for w in line.split():
        if w.startswith(key + "="):
            return w[len(key) + 1:]
    return None


class Conn:
    def __init__(self, path, rcvbuf=None):
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        if rcvbuf:
            self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.s.connect(path)
        self.buf = b""

    def line(self):
        while b"\n" not in self.buf:
            chunk = self.s.recv(65536)
            if not chunk:
                raise RuntimeError("daemon closed the connection")
            self.buf += chunk
        ln, self.buf = self.buf.split(b"\n", 1)
        return ln.decode()

    def cmd(self, text):
        self.s.sendall(text.encode() + b"\n")
        while True:
            ln = self.line()
            if ln.startswith("ok") or ln.startswith("err"):
                return ln


def phase(probe, secs, period):
    lat = []
    t0 = time.monotonic()
    s0 = int(kv(probe.cmd("status"), "step"))
    while time.monotonic() - t0 < secs:
        a = time.monotonic()
        r = probe.cmd("status")
        lat.append((time.monotonic() - a) * 1e3)
        time.sleep(period)
    t1 = time.monotonic()
    s1 = int(kv(probe.cmd("status"), "step"))
    lat.sort()
    p90 = lat[min(len(lat) - 1, int(0.9 * len(lat)))]
    return statistics.median(lat), p90, (s1 - s0) / (t1 - t0), len(lat)


def bench(rheod, n, secs, nstalled, period):
    tmp = tempfile.mkdtemp(prefix="rheod-stall.")
    sock = os.path.join(tmp, "s")
    d = subprocess.Popen([rheod, "--socket", sock, "--data-dir", tmp + "/data", "--log",
                          tmp + "/log"])
    try:
        for _ in range(200):
            if os.path.exists(sock):
                break
            time.sleep(0.05)
        probe = Conn(sock)
        for c in (f"set-n {n}", "prepare", "set-rate 0.01", "run forever"):
            r = probe.cmd(c)
            if not r.startswith("ok"):
                raise RuntimeError(f"{c}: {r}")
        time.sleep(0.5)
        rows = [("0 stalled",) + phase(probe, secs, period)]
        stalled = []
        for _ in range(nstalled):
            c = Conn(sock, rcvbuf=4096)
            for st in ("stress", "energy", "control"):
                c.cmd(f"subscribe {st} every=1")
            stalled.append(c)  # never read again
        time.sleep(0.5)
        rows.append((f"{nstalled} stalled",) + phase(probe, secs, period))
        for c in stalled:
            c.s.close()
        probe.cmd("shutdown")
        d.wait(timeout=30)
        return rows
    finally:
        if d.poll() is None:
            d.kill()
            d.wait()
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    bins = [a for a in sys.argv[1:] if "=" not in a]
    opt = {"n": "100", "secs": "4", "stalled": "3", "period": "0.02"}
    for a in sys.argv[1:]:
        if "=" in a:
            k, v = a.split("=", 1)
            opt[k] = v
    if not bins:
        sys.exit(__doc__)
    print(f"# n={opt['n']} secs={opt['secs']} period={opt['period']}s, "
          f"{os.cpu_count()} processors")
    print(f"{'binary':<40} {'phase':<10} {'status_med_ms':>13} {'status_p90_ms':>13} "
          f"{'steps_per_s':>11} {'replies':>7}")
    for b in bins:
        for name, med, p90, sps, nrep in bench(b, int(opt["n"]), float(opt["secs"]),
                                              int(opt["stalled"]), float(opt["period"])):
            print(f"{b[-40:]:<40} {name:<10} {med:13.2f} {p90:13.2f} {sps:11.0f} {nrep:7d}")


if __name__ == "__main__":
    main()
