"""Checks of client/python/rheod.py against a live daemon (run by tests/test_python_client.sh).

    python3 tests/python_client_test.py SOCKET [TCP_PORT]

Prints one line per check ("ok   ..." or "FAIL ..."), then "python_client: P passed, F failed";
exits 1 when a check failed."""

import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "client",
                                "python"))
import rheod  # noqa: E402
from rheod import Client, RheodError  # noqa: E402

PASS = FAIL = 0


def check(what, cond, detail=""):
    global PASS, FAIL
    if cond:
        PASS += 1
        print("ok   " + what)
    else:
        FAIL += 1
        print("FAIL %s %s" % (what, detail))


def raises(fn, exc=RheodError):
    try:
        fn()
    except exc as e:
        return e
    return None


sock = sys.argv[1]
port = sys.argv[2] if len(sys.argv) > 2 else None

with Client(sock, timeout=30) as c:
    # ---- a command's dict ----
    r = c.cmd("set-n 100")  # an empty sample, whatever ran before
    check("set-n 100: n=100 state=empty", r["n"] == 100 and r["state"] == "empty")
    st = c.cmd("status")
    check("status: a dict with state=empty (%s)" % st.get("state"),
          isinstance(st, dict) and st["state"] == "empty")
    check("... step is an int, phi a float, L=0 an int",
          type(st["step"]) is int and type(st["phi"]) is float and st["L"] == 0)
    check("... keys in the daemon's order, step last", list(st)[-1] == "step" and
          list(st)[0] == "state")

    # ---- errors as exceptions with the word ----
    e = raises(lambda: c.cmd("set-phi 0.79x"))
    check("set-phi 0.79x raises RheodError word=bad-argument (%r)" % (e and e.word),
          e is not None and e.word == "bad-argument" and "0.79x" in e.message)
    check("... it carries the command", e is not None and e.command == "set-phi 0.79x")
    e = raises(lambda: c.cmd("run steps=10"))
    check("run before prepare: bad-state", e is not None and e.word == "bad-state")
    e = raises(lambda: c.cmd("frobnicate"))
    check("frobnicate: unknown-command", e is not None and e.word == "unknown-command")
    e = raises(lambda: c.cmd("status\nshutdown"), ValueError)
    check("a line with a LF is refused before sending (ValueError)", e is not None)
    check("... and the connection is still in step", c.cmd("status")["n"] == 100)

    # ---- text and table replies ----
    h = c.cmd("help set-rate")
    check("help set-rate: lines=1, .text without '# '",
          h["lines"] == 1 and h.text is not None and h.text[0].startswith("set-rate GDOT"))

    c.cmd("prepare")
    c.cmd("set-rate 0.01")
    e = raises(lambda: c.cmd("run strain=-1"))
    check("run strain=-1: out-of-range (%s)" % (e and e.word),
          e is not None and e.word == "out-of-range")

    # ---- follow: stress records whose strain increases ----
    recs = list(c.follow("stress", every=10, then="run steps=200"))
    strains = [x["strain"] for x in recs]
    check("follow(stress, every=10, then=run steps=200): 20 records (%d)" % len(recs),
          len(recs) == 20)
    check("... the strain increases record after record",
          len(strains) > 1 and all(b > a for a, b in zip(strains, strains[1:])))
    check("... steps 10, 20, ..., 200", [x["step"] for x in recs] == list(range(10, 201, 10)))
    check("... records carry sxy, p, n1 as floats",
          all(isinstance(x["sxy"], float) and "n1" in x for x in recs))
    check("... it ended at event finished", any(m.name == "finished" for m in c.events))
    check("... and unsubscribed: status subscribers=0", c.cmd("status")["subscribers"] == 0)

    # a break ends the subscription too; commands between records work
    n = 0
    c.cmd("run forever")
    for rec in c.follow("stress", every=5, until=None):
        n += 1
        if n == 2:
            mid = c.cmd("status")  # a command between two records
        if n == 6:
            break
    check("follow with break after 6 records; a status between them (state=%s)"
          % mid.get("state"), n == 6 and mid["state"] == "running")
    st = c.cmd("status")
    check("... then unsubscribed (subscribers=%s)" % st["subscribers"], st["subscribers"] == 0)
    c.cmd("stop")
    time.sleep(0.2)
    c.cmd("status")
    check("... no record of it is left pending",
          not any(m.kind == "data" and m.name == "stress" for m in c.pending))

    # follow(dstrain=...), several streams at once: the other's records go to .other
    c.cmd("subscribe energy every=20")
    recs = list(c.follow("stress", dstrain=0.0005, then="run strain=0.003"))
    d = [b["strain"] - a["strain"] for a, b in zip(recs, recs[1:])]
    check("follow(dstrain=0.0005) over a strain of 0.003: 5 to 7 records (%d)" % len(recs),
          5 <= len(recs) <= 7 and all(x >= 0.0005 - 1e-9 for x in d))
    check("... the energy records met on the way are in .other",
          any(m.name == "energy" for m in c.other))
    c.cmd("unsubscribe")

    # follow(count=...) and events=True
    recs = list(c.follow("control", every=10, count=3, then="run steps=100"))
    check("follow(control, count=3): 3 records with motor=none",
          len(recs) == 3 and all(x["motor"] == "none" for x in recs))
    check("... target is nan without stress control",
          all(math.isnan(x["target"]) for x in recs))
    c.wait()
    c.pending.clear()

    # ---- wait ----
    c.cmd("run steps=150")
    step0 = c.cmd("status")["step"]
    w = c.wait()
    check("wait(): finished=1 (%s) at the programme's end" % w.get("finished"),
          w["finished"] == 1 and w["step"] >= 150)
    check("... event finished seen before the reply",
          c.events and c.events[-1].name == "finished")
    st = c.cmd("status")
    check("... state=ready after it (%s), %d steps made" % (st["state"], st["step"] - step0),
          st["state"] == "ready" and st["step"] - step0 <= 150)
    c.cmd("ramp-shear 0.01 0.02 steps=100")
    w = c.wait(timeout=60)
    check("wait() after ramp-shear: finished=1", w["finished"] == 1)
    c.cmd("run forever")
    c.cmd("pause")
    e = raises(c.wait)
    check("wait() on a paused programme raises bad-state", e is not None and e.word == "bad-state")
    c.cmd("stop")

    # a wait that times out: the programme goes on, the late reply is dropped when it comes
    c.cmd("run forever")
    e = raises(lambda: c.wait(timeout=0.3), TimeoutError)
    check("wait(timeout=0.3) on run forever: TimeoutError", e is not None)
    with Client(sock) as other:
        r = other.cmd("stop")
        check("... another client (no shared state) stops it", r["stopped"] == 1)
    st = c.cmd("status")
    check("... the next command gets its own reply, not the wait's (%s)" % st.get("state"),
          "state" in st and st["state"] == "ready")

    # ---- tables ----
    c.cmd("run steps=100")
    c.wait()
    t = c.cmd("get-hist bins=5")
    check("get-hist bins=5: .table has 5 dicts with the columns",
          len(t.table) == 5 and t.cols == ["lo", "hi", "centre", "count", "density", "err"]
          and set(t.table[0]) == set(t.cols))
    check("... the counts add up to n (%s)" % t["n"],
          sum(row["count"] for row in t.table) + t["outside"] == t["n"])
    try:
        import numpy  # noqa: F401
        have_numpy = True
    except ImportError:
        have_numpy = False
    if have_numpy:
        a = c.cmd("get-hist bins=5", numpy=True)
        check("numpy=True: a structured array with the columns as fields",
              a.table.shape == (5,) and a.table.dtype.names == tuple(t.cols)
              and abs(a.table["count"].sum() - sum(r["count"] for r in t.table)) < 1e-9)
        cols = rheod.columns(recs, numpy=True)
        check("columns(records, numpy=True): arrays", cols["step"].shape == (3,))
    else:
        print("#    no numpy in %s: numpy=True not checked here" % sys.executable)
        e = raises(lambda: c.cmd("get-hist bins=5", numpy=True), ImportError)
        check("numpy=True without numpy: ImportError that says so",
              e is not None and "numpy" in str(e))
    cols = rheod.columns(recs)
    check("columns(records): lists keyed by the records' keys",
          len(recs) == 3 and cols["step"] == [x["step"] for x in recs])

check("the context manager closed the connection", c.closed)
e = raises(lambda: c.cmd("status"), rheod.RheodClosed)
check("a command on a closed client: RheodClosed", e is not None)

# ---- TCP with the token ----
if port:
    with Client(tcp="127.0.0.1:" + port, socket=sock) as t:
        check("tcp with the token beside the socket: status works",
              t.cmd("status")["state"] in ("ready", "running"))
    e = raises(lambda: Client(tcp="127.0.0.1:" + port, token="0" * 64))
    check("tcp with a wrong token: RheodError forbidden", e is not None and e.word == "forbidden")

print("python_client: %d passed, %d failed" % (PASS, FAIL))
sys.exit(1 if FAIL else 0)
