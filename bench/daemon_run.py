#!/usr/bin/env python3
"""The standard scene through the daemon, one client subscribed to every step's stress.

    bench/daemon_run.py SOCKET DATAFILE [gdot=1e-4] [warm=2000] [steps=20000] [every=1]

DATAFILE is a LAMMPS data file in the daemon's data directory (import-lammps takes the
configuration from it, as rheod-bench speed data= does for the bare core).  The client reads
every record as it comes.  Prints one line of key=value: the wall time of the timed run as
the client sees it (from the reply to `run` to the reply to `wait`), particle-steps per
second, and the records received (one per `every` steps expected, none dropped; every=0:
no subscription, the daemon's own cost alone)."""
import socket
import sys
import time


class Conn:
    """Lines from the socket, split a chunk at a time (a per-line split of a large buffer is
    quadratic, and the client shares the two cores with the daemon)."""

    def __init__(self, path):
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.s.connect(path)
        self.part = b""
        self.lines = []
        self.pos = 0

    def line(self):
        while self.pos == len(self.lines):
            chunk = self.s.recv(1 << 20)
            if not chunk:
                raise RuntimeError("daemon closed the connection")
            *whole, self.part = (self.part + chunk).split(b"\n")
            self.lines, self.pos = whole, 0
        self.pos += 1
        return self.lines[self.pos - 1].decode()

    def cmd(self, text):
        """Sends one command; returns (reply, lines that came before it)."""
        self.s.sendall(text.encode() + b"\n")
        before = []
        while True:
            ln = self.line()
            if ln.startswith("ok") or ln.startswith("err"):
                if ln.startswith("err"):
                    raise RuntimeError(f"{text}: {ln}")
                return ln, before
            before.append(ln)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    sock, data = sys.argv[1], sys.argv[2]
    opt = {"gdot": "1e-4", "warm": "2000", "steps": "20000", "every": "1"}
    for kv in sys.argv[3:]:
        k, v = kv.split("=", 1)
        opt[k] = v
    with open(data) as f:  # the atom count from the header
        n = next(int(l.split()[0]) for l in f if l.strip().endswith("atoms"))
    c = Conn(sock)
    c.cmd(f"set-n {n}")
    c.cmd(f"import-lammps {data.rsplit('/', 1)[-1]}")
    c.cmd(f"set-rate {opt['gdot']}")
    c.cmd(f"run steps={opt['warm']}")
    c.cmd("wait")
    if int(opt["every"]) > 0:
        c.cmd(f"subscribe stress every={opt['every']}")
    steps = int(opt["steps"])
    t0 = time.monotonic()
    c.cmd(f"run steps={steps}")
    reply, lines = c.cmd("wait")
    t1 = time.monotonic()
    records = sum(1 for l in lines if l.startswith("data stress"))
    dropped = sum(1 for l in lines if l.startswith("event dropped"))
    wall = t1 - t0
    print(f"n={n} steps={steps} wall={wall:.3f} rate={n * steps / wall:.4g} "
          f"records={records} dropped_events={dropped} finished={'finished=1' in reply}")
    if int(opt["every"]) > 0:
        c.cmd("unsubscribe")


if __name__ == "__main__":
    main()
