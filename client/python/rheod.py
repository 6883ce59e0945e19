"""rheod's protocol from Python: a client for the virtual rheometer daemon.

    from rheod import Client, RheodError

    with Client("/tmp/rheod.sock") as c:
        c.cmd("set-n 400")
        c.cmd("prepare")
        c.cmd("set-rate 0.01")
        for rec in c.follow("stress", every=50, then="run steps=500"):
            print(rec["strain"], rec["sxy"])
        print(c.cmd("get-stress")["sxy"])

Standard library only; numpy is used when it is there and asked for (tables as structured
arrays). Nothing is global: each Client owns its connection, so several can be open at
once (a notebook may hold one per daemon). The wire protocol is docs/protocol.md and
docs/protocol-syntax.md; what this module relies on:

- Every command line gets exactly one reply, in order: `ok key=value ...` or
  `err WORD message`. `ok rows=K cols=a,b,...` is followed by exactly K rows of numbers,
  `ok lines=K` by exactly K lines starting with "# ". A reply is written in one piece, so
  no asynchronous line falls between a table's header and its rows.
- Asynchronous lines, `data STREAM key=value ...` and `event NAME key=value ...`, may
  come before any reply. They are never a reply: cmd() keeps them (Client.pending, for
  follow(); events also in Client.events) and reads on to the reply.
- Values are single words without `=`: integers in decimal, reals in %.17g (`nan`, `inf`
  and `-inf` only in data and event records), anything else a word. cmd() gives ints as
  int, reals as float, the rest as str (a real that %.17g writes as a whole number, such
  as strain=0, comes as an int: the same in arithmetic).

The physics, the commands and their keys are the daemon's: see docs/protocol.md, or
`Client.cmd("help")`. docs/python.md has a worked example (run by the tests).
"""

import collections
import math
import os
import re
import socket as _socket
import time

__all__ = ["Client", "RheodError", "RheodClosed", "ProtocolError", "Reply", "Message",
           "columns"]

MAX_COMMAND = 4096       # the daemon's line limit, CR/LF not counted
MAX_LINE = 1 << 20       # longest line accepted from the daemon (as rheoctl)
END_EVENTS = ("finished", "stopped", "unstable", "shutdown")

_INT = re.compile(r"[-+]?[0-9]+\Z")
_REAL = re.compile(r"[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\Z")
_SPECIAL = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
_DEFAULT = object()  # "the client's timeout", where None means "no limit"


class RheodError(Exception):
    """An `err WORD message` reply. .word is the stable error word (bad-argument,
    out-of-range, bad-state, busy, unstable, ...: docs/protocol.md, "Error words"); branch
    on it, never on .message. .command is the line that got the reply."""

    def __init__(self, word, message, command=None):
        self.word = word
        self.message = message
        self.command = command
        super().__init__("%s: %s%s" % (word, message,
                                        " (command: %s)" % command if command else ""))


class RheodClosed(ConnectionError):
    """The daemon closed the connection (after `quit`, `shutdown`, or when it stops)."""


class ProtocolError(Exception):
    """The daemon sent something that is not the protocol (or a line over MAX_LINE)."""


def _value(word):
    if _INT.match(word):
        return int(word)
    if word in _SPECIAL:
        return _SPECIAL[word]
    if _REAL.match(word):
        return float(word)
    return word


def _pairs(words, into, convert):
    for w in words:
        k, eq, v = w.partition("=")
        if eq and k:
            into[k] = _value(v) if convert else v


class Reply(dict):
    """An `ok` reply: its key=value pairs as a dict (in the daemon's order), and
    .line: the reply line as sent,
    .table: for `ok rows=K cols=...` the rows, a list of dicts keyed by the columns, or a
            numpy structured array (one field per column) when numpy was asked for;
            None for other replies,
    .cols:  the column names (a list) or None,
    .text:  for `ok lines=K` the K lines without their "# ", else None."""

    def __init__(self, line, convert=True):
        super().__init__()
        self.line = line
        self.table = None
        self.cols = None
        self.text = None
        _pairs(line.split()[1:], self, convert)

    def __repr__(self):
        extra = ""
        if self.table is not None:
            extra = " +table[%d rows]" % len(self.table)
        elif self.text is not None:
            extra = " +text[%d lines]" % len(self.text)
        return "Reply(%s)%s" % (dict.__repr__(self), extra)


class Message(dict):
    """An asynchronous line: .kind is "data" or "event", .name the stream or the event
    (stress, energy, control; finished, stopped, unstable, dropped, ...), .line the line;
    the dict holds its key=value pairs (nan where the daemon says nan)."""

    def __init__(self, line, convert=True):
        super().__init__()
        words = line.split()
        self.line = line
        self.kind = words[0]
        self.name = words[1] if len(words) > 1 else ""
        _pairs(words[2:], self, convert)

    def __repr__(self):
        return "Message(%s %s %s)" % (self.kind, self.name, dict.__repr__(self))


def _check_command(line):
    if not isinstance(line, str):
        raise TypeError("a command is a str, not %s" % type(line).__name__)
    if len(line) > MAX_COMMAND:
        raise ValueError("command longer than %d bytes" % MAX_COMMAND)
    for ch in line:
        if not (" " <= ch <= "~" or ch == "\t"):
            # a CR or LF would smuggle a second command in; the daemon refuses the rest
            raise ValueError("a command holds printable ASCII and tabs only, not %r" % ch)
    if not line.strip():
        raise ValueError("empty command (the daemon would not reply)")


def columns(records, keys=None, numpy=False):
    """The records of follow() (dicts) as columns: a dict key -> list, or key -> numpy
    array with numpy=True. keys: which (default: those of the first record, in order); a
    record without a key gives nan there."""
    records = list(records)
    if keys is None:
        keys = list(records[0].keys()) if records else []
    out = {k: [r.get(k, math.nan) for r in records] for k in keys}
    if numpy:
        np = _numpy()
        out = {k: np.asarray(v) for k, v in out.items()}
    return out


def _numpy():
    try:
        import numpy
    except ImportError as e:  # asked for, not there: say so rather than fall back silently
        raise ImportError("numpy=True needs numpy (python3-numpy)") from e
    return numpy


class Client:
    """One connection to rheod.

    Client(socket) connects to the Unix socket at that path (default: $RHEOD_SOCKET).
    Client(tcp="127.0.0.1:7100", token=..., token_file=...) connects over TCP (a daemon
    started with --tcp) and authenticates with `auth TOKEN`: the token given, else the
    first line of token_file, else of $RHEOD_TOKEN_FILE, else of SOCKET.token beside the
    socket named (which `rheod --tcp` writes).

    timeout: seconds a reply may take (None: no limit). A `wait` may take as long as its
    programme: wait() has its own timeout, default none. numpy: default for cmd()'s tables.
    convert: ints and floats for numeric values (False: every value a str).

    Use it as a context manager, or call close(). Not for use by two threads at once."""

    def __init__(self, socket=None, tcp=None, token=None, token_file=None, timeout=60.0,
                 numpy=False, convert=True, max_pending=65536):
        self._sock = None
        self._buf = bytearray()
        self._owed = 0      # replies of commands that timed out: dropped when they come
        self.timeout = timeout
        self.numpy = numpy
        self.convert = convert
        # asynchronous lines not yet taken by follow() (oldest first; the oldest go when
        # max_pending is reached: count in .lost)
        self.pending = collections.deque()
        self.max_pending = max_pending
        self.lost = 0
        self.events = collections.deque(maxlen=1000)  # every event seen, newest last
        self.dropped = 0    # records the daemon dropped for us (`event dropped n=K`)
        # records of other streams that a follow() passed over, newest last
        self.other = collections.deque(maxlen=10000)
        if socket is None and tcp is None:
            socket = os.environ.get("RHEOD_SOCKET")
            if not socket:
                raise ValueError("no socket: Client('/path/to/rheod.sock'), or set RHEOD_SOCKET")
        self.address = tcp if tcp is not None else socket
        if tcp is not None:
            host, port = self._split_hostport(tcp)
            self._sock = _socket.create_connection((host, port), timeout=10)
            try:
                self._auth(token, token_file, socket)
            except BaseException:
                self.close()
                raise
        else:
            s = _socket.socket(_socket.AF_UNIX, _socket.SOCK_STREAM)
            try:
                s.settimeout(10)
                s.connect(socket)
            except BaseException:
                s.close()
                raise
            self._sock = s

    @staticmethod
    def _split_hostport(spec):
        m = re.match(r"\[([^\]]+)\]:([0-9]+)\Z", spec) or re.match(r"([^:]+):([0-9]+)\Z", spec)
        if not m:
            raise ValueError("tcp= wants HOST:PORT (e.g. 127.0.0.1:7100), not %r" % spec)
        return m.group(1), int(m.group(2))

    def _auth(self, token, token_file, socket):
        if token is None:
            path = token_file or os.environ.get("RHEOD_TOKEN_FILE") or (
                socket + ".token" if socket else None)
            if not path:
                raise ValueError("TCP needs the daemon's token: token=, token_file=, "
                                 "$RHEOD_TOKEN_FILE, or socket= (its SOCKET.token)")
            with open(path) as f:
                token = f.readline().strip()
        self.cmd("auth " + token)

    # ---- context manager ----

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def close(self):
        """Closes the connection. The daemon executes and answers what was sent before
        (unanswered here), then closes its end; subscriptions end with it."""
        s, self._sock = self._sock, None
        if s is not None:
            try:
                s.shutdown(_socket.SHUT_WR)
            except OSError:
                pass
            s.close()

    @property
    def closed(self):
        return self._sock is None

    # ---- lines ----

    def _read_line(self, deadline):
        """The next line (str, no LF; a CR before it dropped). socket.timeout past
        deadline (a time.monotonic() value, or None)."""
        while True:
            i = self._buf.find(b"\n")
            if i >= 0:
                raw = bytes(self._buf[:i])
                del self._buf[:i + 1]
                if raw.endswith(b"\r"):
                    raw = raw[:-1]
                return raw.decode("ascii", "replace")
            if len(self._buf) > MAX_LINE:
                raise ProtocolError("a line from rheod longer than %d bytes" % MAX_LINE)
            if self._sock is None:
                raise RheodClosed("the connection is closed")
            if deadline is None:
                self._sock.settimeout(None)
            else:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise _socket.timeout("timed out")
                self._sock.settimeout(left)
            chunk = self._sock.recv(65536)
            if not chunk:
                self.close()
                raise RheodClosed("rheod closed the connection")
            self._buf += chunk

    def _keep_async(self, line):
        m = Message(line, self.convert)
        if m.kind == "event":
            self.events.append(m)
            if m.name == "dropped":
                self.dropped += int(m.get("n", 0))
        if len(self.pending) >= self.max_pending:
            self.pending.popleft()
            self.lost += 1
        self.pending.append(m)
        return m

    @staticmethod
    def _first(line):
        return line.split(" ", 1)[0].split("\t", 1)[0]

    def _read_reply(self, deadline, numpy):
        """Reads on to the next reply (keeping async lines); returns (line, Reply), or
        (line, (word, message)) for an err reply."""
        while True:
            line = self._read_line(deadline)
            first = self._first(line)
            if first in ("data", "event"):
                self._keep_async(line)
                continue
            if first == "err":
                parts = line.split(" ", 2)
                return line, (parts[1] if len(parts) > 1 else "internal",
                              parts[2] if len(parts) > 2 else "")
            if first != "ok":
                raise ProtocolError("not a reply: %r" % line[:200])
            r = Reply(line, self.convert)
            words = dict(w.partition("=")[::2] for w in line.split()[1:] if "=" in w)
            if "rows" in words and _INT.match(words["rows"]):
                k = int(words["rows"])
                cols = words.get("cols", "").split(",") if words.get("cols") else []
                rows = [self._read_line(deadline) for _ in range(k)]
                r.cols = cols
                r.table = self._table(rows, cols, numpy)
            elif "lines" in words and _INT.match(words["lines"]):
                k = int(words["lines"])
                text = [self._read_line(deadline) for _ in range(k)]
                r.text = [t[2:] if t.startswith("# ") else t for t in text]
            return line, r

    def _table(self, rows, cols, numpy):
        vals = [[_value(w) for w in row.split()] for row in rows]
        for i, v in enumerate(vals):
            if len(v) != len(cols):
                raise ProtocolError("table row %d has %d values for %d columns"
                                    % (i, len(v), len(cols)))
        if numpy:
            np = _numpy()
            arr = np.zeros(len(vals), dtype=[(c, "f8") for c in cols])
            for j, c in enumerate(cols):
                arr[c] = [float(v[j]) for v in vals]
            return arr
        return [dict(zip(cols, v)) for v in vals]

    def _settle_owed(self, deadline):
        while self._owed:
            self._read_reply(deadline, False)
            self._owed -= 1

    # ---- commands ----

    def send(self, line):
        """Sends one command line without reading its reply (read it with reply())."""
        _check_command(line)
        if self._sock is None:
            raise RheodClosed("the connection is closed")
        self._sock.settimeout(self.timeout)
        self._sock.sendall(line.encode("ascii") + b"\n")

    def reply(self, timeout=_DEFAULT, numpy=None, command=None):
        """Reads the next reply: a Reply, or raises RheodError for an `err` reply.
        timeout: seconds (default: the client's; None: no limit). A reply that does not
        come in time raises TimeoutError; it is then read and dropped when it comes."""
        t = self.timeout if timeout is _DEFAULT else timeout
        deadline = None if t is None else time.monotonic() + t
        try:
            self._settle_owed(deadline)
            line, r = self._read_reply(deadline, self.numpy if numpy is None else numpy)
        except _socket.timeout:
            self._owed += 1
            raise TimeoutError("no reply from rheod within %s s%s"
                               % (t, " to %r" % command if command else "")) from None
        if isinstance(r, tuple):
            raise RheodError(r[0], r[1], command)
        return r

    def cmd(self, line, timeout=_DEFAULT, numpy=None):
        """Sends one command line and returns its reply (a dict: see Reply), or raises
        RheodError with the error word and message. Data and event lines that come before
        the reply are kept for follow() (and events in .events)."""
        self.send(line)
        return self.reply(timeout=timeout, numpy=numpy, command=line)

    def __call__(self, line, **kw):
        return self.cmd(line, **kw)

    def wait(self, timeout=None):
        """Waits until the sample has no programme left to run (`wait`): returns the reply
        (finished=1 when it reached its length, finished=0 when it was stopped); raises
        RheodError with word "unstable" when a step failed, "bad-state" on a paused
        programme. Records and events that come meanwhile are kept for follow() and in
        .events. timeout: seconds (default None: no limit, a programme may take hours);
        past it, TimeoutError (the programme goes on; the reply is dropped when it comes,
        and the daemon holds this connection's later commands until then)."""
        return self.cmd("wait", timeout=timeout)

    def status(self):
        """`status` as a dict."""
        return self.cmd("status")

    # ---- streams ----

    def follow(self, stream="stress", every=None, dstrain=None, then=(), count=None,
               until=END_EVENTS, timeout=None, events=False):
        """Subscribes to a stream (`subscribe STREAM every=K` or `dstrain=X`; every=10 when
        neither is given) and yields its records as dicts (a Message: rec["strain"],
        rec["sxy"], ...; the keys of docs/protocol.md, "Data streams").

        A generator: nothing is sent before the first record is asked for. then: a command
        (or several) sent once subscribed, so that no record of the run it starts is
        missed, e.g. then="run strain=0.1"; an err reply raises RheodError.
        Ends after count records, at an event named in until (default: finished, stopped,
        unstable, shutdown; None or () for none: break out of the loop yourself), when no
        line came for timeout seconds (None: no limit), or when the daemon closes the
        connection. events=True yields the events too (Message with .kind "event").
        Lines that came before the subscription are set aside (events are in .events, data
        records go to .other), and so are other streams' records met on the way. At the
        end (also on break) the stream is unsubscribed; lines after the end stay in
        .pending."""
        if every is not None and dstrain is not None:
            raise ValueError("every= or dstrain=, not both")
        rate = "dstrain=%r" % dstrain if dstrain is not None else "every=%d" % (
            10 if every is None else every)
        until = (until,) if isinstance(until, str) else tuple(until or ())
        self.cmd("subscribe %s %s" % (stream, rate))
        # what came before the subscription is not this follow's: an old `event finished`
        # would end it at once (events stay in .events, other streams' records go to .other)
        self._set_aside()
        subscribed = True
        n = 0
        try:
            for line in ([then] if isinstance(then, str) else list(then)):
                self.cmd(line)
            while count is None or n < count:
                m = self._next_async(timeout)
                if m is None:
                    return
                if m.kind == "event":
                    if events:
                        yield m
                    if m.name in until:
                        if m.name == "shutdown":
                            subscribed = False
                        return
                    continue
                if m.name != stream:
                    self.other.append(m)
                    continue
                n += 1
                yield m
        except RheodClosed:
            subscribed = False
            return
        finally:
            if subscribed and self._sock is not None:
                try:
                    self.cmd("unsubscribe %s" % stream)
                    # no record follows the reply: drop the ones that came before it
                    self.pending = collections.deque(
                        m for m in self.pending if not (m.kind == "data" and m.name == stream))
                except (RheodError, RheodClosed, OSError, TimeoutError):
                    pass

    def _set_aside(self):
        while self.pending:
            m = self.pending.popleft()
            if m.kind == "data":
                self.other.append(m)

    def _next_async(self, timeout):
        """The oldest kept asynchronous line, else the next one read (None after timeout
        seconds without one). A reply here would be a protocol error: none is owed."""
        if self.pending:
            return self.pending.popleft()
        deadline = None if timeout is None else time.monotonic() + timeout
        try:
            self._settle_owed(deadline)
            line = self._read_line(deadline)
        except _socket.timeout:
            return None
        first = self._first(line)
        if first not in ("data", "event"):
            raise ProtocolError("a reply with no command outstanding: %r" % line[:200])
        self._keep_async(line)
        return self.pending.popleft()
