#!/usr/bin/env python3
"""An independent I++ DME client for `pcmm serve`, written from the specification (1.4.3).

Every response line is checked strictly: its characters and CR LF, the grammar of section
6.1.4.2 (ippdme.lark, parsed with lark), the tag and the order of a transaction (`&`, data or
errors, `%`), each error's severity and text against the list of section 8.2, and every number
against the server's promise (at most 16 digits, six decimals). Then it runs a measurement
session (start, home, tool, properties, 25 points on the scenario's sphere in the ISO 10360-5
pattern, get, end) and the error cases (an out-of-reach GoTo, a PtMeas into air, the error
state until ClearAllErrors, bad lines, unknown and unsupported commands, AbortE during a move,
a second client, a client leaving mid-move).

    client.py --port PORT --scenario SCENARIO.toml [--host 127.0.0.1]

Prints one line per check and `N passed, N failed`; exits 1 on a failure.
"""

import argparse
import math
import pathlib
import re
import socket
import sys
import time
import tomllib

from lark import Lark, Token, Tree
from lark.exceptions import LarkError

HERE = pathlib.Path(__file__).resolve().parent
GRAMMAR = Lark((HERE / "ippdme.lark").read_text(), start=["response", "command"], parser="earley", lexer="dynamic")

# Section 8.2: default severity and text of each error number.
ERRORS = {
    0: (0, "Buffer full"),
    1: (2, "Illegal tag"),
    2: (2, "No space at pos. 6"),
    3: (2, "Reserved"),
    4: (2, "Reserved"),
    5: (2, "Reserved"),
    6: (2, "Transaction aborted (Use ClearAllErrors To Continue)"),
    7: (3, "Illegal character"),
    8: (3, "Protocol error"),
    500: (3, "Emergency stop"),
    501: (3, "Unsupported command"),
    502: (3, "Incorrect arguments"),
    503: (9, "Controller communications failure"),
    504: (1, "Argument out of range"),
    505: (3, "Argument not recognized"),
    506: (3, "Argument not supported"),
    507: (3, "Illegal command"),
    508: (3, "Bad context"),
    509: (3, "Bad argument"),
    510: (3, "Bad property"),
    511: (3, "Error processing method"),
    512: (1, "No daemons are active"),
    513: (2, "Daemon does not exist"),
    514: (2, "Use ClearAllErrors to continue"),
    515: (2, "Daemon already exists"),
    1000: (3, "Machine in error state"),
    1001: (2, "Illegal touch"),
    1002: (9, "Axis does not exist"),
    1003: (2, "No touch"),
    1004: (9, "Number of angles not supported on current device"),
    1005: (3, "Error during home"),
    1006: (2, "Surface not found"),
    1007: (3, "Theta out of range"),
    1008: (3, "Target position out of machine volume"),
    1009: (3, "Air pressure out of range"),
    1010: (2, "Vector has no norm"),
    1011: (2, "Unable to move"),
    1012: (2, "Bad lock combinations"),
    1500: (3, "Failed to re-seat head"),
    1501: (3, "Probe not armed"),
    1502: (3, "Tool not found"),
    1503: (3, "Tool not defined"),
    2000: (3, "Tool not calibrated"),
    2001: (2, "Head error excessive force"),
    2002: (3, "Type of probe does not allow this operation"),
    2500: (3, "Machine limit encountered [Move Out Of Limits]"),
    2501: (3, "Axis not active"),
    2502: (3, "Axis position error"),
    2503: (9, "Scale read head failure"),
    2504: (3, "Collision"),
    2505: (2, "Specified angle out of range"),
    2506: (2, "Part not aligned"),
}

# The server writes every number with six decimals (a fixed format, section 6.1.4.2 numbers),
# but the Bool of these answers (0 or 1).
SERVER_NUMBER = re.compile(r"-?[0-9]+\.[0-9]{6}")
FLAGS = ("IsHomed(", "IsUserEnabled(", "ErrStatus(")


class ProtocolViolation(AssertionError):
    pass


def digits(number):
    mantissa = re.split("[Ee]", number)[0]
    return sum(c.isdigit() for c in mantissa)


class Line:
    """One response line, checked: kind (& % # !), tag, and its parts."""

    def __init__(self, raw):
        self.raw = raw
        if any(not 32 <= ord(c) <= 126 for c in raw):
            raise ProtocolViolation(f"character outside 32-126 in {raw!r}")
        try:
            tree = GRAMMAR.parse(raw, start="response")
        except LarkError as e:
            raise ProtocolViolation(f"not a response of the grammar: {raw!r}: {e}") from None
        node = tree.children[0]
        self.kind = {"ack": "&", "done": "%", "data": "#", "error": "!"}[node.data]
        self.tag = raw[:5]
        if self.tag in ("00000",):
            raise ProtocolViolation(f"tag 00000 in {raw!r}")
        self.numbers = [t.value for t in node.scan_values(lambda v: isinstance(v, Token) and v.type == "NUMBER")]
        for n in self.numbers:
            if digits(n) > 16:
                raise ProtocolViolation(f"number {n} has more than 16 digits: {raw!r}")
        if self.kind == "#":
            self.data = raw[8:]
            flag = self.data.startswith(FLAGS) and len(self.numbers) == 1 and self.numbers[0] in ("0", "1")
            for n in self.numbers:
                if not (flag or SERVER_NUMBER.fullmatch(n)):
                    raise ProtocolViolation(f"number {n} not written with six decimals: {raw!r}")
        if self.kind == "!":
            m = re.fullmatch(r'..... ! Error\( *(\d) *, *(\d{4}) *, *"([^"]+)" *, *"([^"]+)" *\)', raw)
            if not m:
                raise ProtocolViolation(f"error line not in the server's layout: {raw!r}")
            self.severity, self.code, self.method, self.text = int(m[1]), int(m[2]), m[3], m[4]
            if self.code not in ERRORS:
                raise ProtocolViolation(f"error {self.code:04d} is not in the specification's list: {raw!r}")
            sev, text = ERRORS[self.code]
            if (self.severity, self.text) != (sev, text):
                raise ProtocolViolation(f"error {self.code:04d} must be ({sev}, {text!r}): {raw!r}")

    def values(self):
        """The data line's properties as {name: [numbers]} (X(1), Y(2) -> {'X': [1.0], ...})."""
        out = {}
        for m in re.finditer(r"([A-Za-z][A-Za-z0-9.]*)\(([^()]*)\)", self.data):
            out[m[1]] = [float(v) for v in m[2].split(",") if v.strip()]
        return out

    def __repr__(self):
        return self.raw


class Transaction:
    def __init__(self, tag):
        self.tag = tag
        self.acked = False
        self.data = []
        self.errors = []
        self.done = False

    def codes(self):
        return [e.code for e in self.errors]


class Client:
    def __init__(self, host, port, timeout=60.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.settimeout(timeout)
        self.buf = b""
        self.tag = 0
        self.etag = 0
        self.open = {}  # tag -> Transaction not yet complete
        self.completed = set()
        self.events = []  # lines of daemons and E0000
        self.lines = 0

    def close(self):
        self.sock.close()

    def next_tag(self, event=False):
        if event:
            self.etag = self.etag % 9999 + 1
            return f"E{self.etag:04d}"
        self.tag = self.tag % 99999 + 1
        return f"{self.tag:05d}"

    def write(self, raw):
        self.sock.sendall(raw.encode("latin-1") if isinstance(raw, str) else raw)

    def send(self, method, event=False, tag=None, bad=False):
        tag = tag or self.next_tag(event)
        line = f"{tag} {method}"
        if not bad:
            GRAMMAR.parse(line, start="command")  # the client's own lines follow the grammar too
        self.open[tag] = Transaction(tag)
        self.write(line + "\r\n")
        return tag

    def read_line(self):
        while b"\r\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ProtocolViolation("the server closed the connection")
            self.buf += chunk
        raw, self.buf = self.buf.split(b"\r\n", 1)
        if b"\r" in raw or b"\n" in raw:
            raise ProtocolViolation(f"a lone CR or LF in {raw!r}")
        self.lines += 1
        line = Line(raw.decode("latin-1"))
        self.file(line)
        return line

    def file(self, line):
        """Check the line against the open transactions and record it."""
        t = self.open.get(line.tag)
        if t is None:
            if line.tag.startswith("E") and (line.kind == "#" or line.tag == "E0000"):
                self.events.append(line)
                return
            raise ProtocolViolation(f"a line for no open transaction: {line}")
        if line.kind == "&":
            if t.acked or t.data or t.errors:
                raise ProtocolViolation(f"an Ack out of place: {line}")
            t.acked = True
            return
        if not t.acked and not (line.kind in "!%" and line.tag.startswith("0")):
            raise ProtocolViolation(f"{line.kind} before the Ack: {line}")
        if line.kind == "#":
            if t.errors:
                raise ProtocolViolation(f"data after an error: {line}")
            t.data.append(line)
        elif line.kind == "!":
            t.errors.append(line)
        else:
            # Section 6.2.3: no transaction completes before one started earlier.
            earlier = [k for k in self.open if k < line.tag and k[0] == line.tag[0] == "0" and self.open[k].acked]
            if earlier and t.acked:
                raise ProtocolViolation(f"{line} completes before {earlier[0]}")
            t.done = True
            del self.open[line.tag]
            self.completed.add(line.tag)

    def wait(self, tag):
        while tag not in self.completed:
            self.read_line()
        return tag

    def transact(self, method, event=False, bad=False):
        tag = self.send(method, event, bad=bad)
        t = self.open[tag]
        self.wait(tag)
        return t

    def ok(self, method, event=False, data=None):
        t = self.transact(method, event)
        if t.errors:
            raise ProtocolViolation(f"{method}: unexpected {t.errors}")
        if data is not None and len(t.data) != data:
            raise ProtocolViolation(f"{method}: {len(t.data)} data lines, expected {data}")
        return t

    def fails(self, method, code, event=False, bad=False):
        t = self.transact(method, event, bad)
        if code not in t.codes() or t.data:
            raise ProtocolViolation(f"{method}: expected error {code:04d}, got {t.errors} {t.data}")
        return t

    def position(self):
        v = self.ok("Get(X(), Y(), Z())", data=1).data[0].values()
        return [v["X"][0], v["Y"][0], v["Z"][0]]


# ---- geometry ---------------------------------------------------------------------------

def iso10360_normals():
    """25 directions: the pole; 4 at 22.5 deg from it, 8 at 45, 4 at 67.5, 8 on the equator."""
    out = [(0.0, 0.0, 1.0)]
    for count, polar, offset in [(4, 22.5, 0.0), (8, 45.0, 22.5), (4, 67.5, 45.0), (8, 90.0, 0.0)]:
        t = math.radians(polar)
        for j in range(count):
            p = math.radians(offset + 360.0 * j / count)
            out.append((math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)))
    return out


def solve(a, b):
    """Gaussian elimination with partial pivoting."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            for k in range(c, n + 1):
                m[r][k] -= f * m[c][k]
    x = [0.0] * n
    for r in reversed(range(n)):
        x[r] = (m[r][n] - sum(m[r][k] * x[k] for k in range(r + 1, n))) / m[r][r]
    return x


def fit_sphere(points):
    """Least-squares sphere (centre, radius) through points: algebraic start, Gauss-Newton."""
    a = [[2 * p[0], 2 * p[1], 2 * p[2], 1.0] for p in points]
    b = [p[0] ** 2 + p[1] ** 2 + p[2] ** 2 for p in points]
    ata = [[sum(a[k][i] * a[k][j] for k in range(len(a))) for j in range(4)] for i in range(4)]
    atb = [sum(a[k][i] * b[k] for k in range(len(a))) for i in range(4)]
    cx, cy, cz, d = solve(ata, atb)
    r = math.sqrt(d + cx * cx + cy * cy + cz * cz)
    for _ in range(20):
        rows, res = [], []
        for p in points:
            dx, dy, dz = p[0] - cx, p[1] - cy, p[2] - cz
            n = math.sqrt(dx * dx + dy * dy + dz * dz)
            rows.append([-dx / n, -dy / n, -dz / n, -1.0])
            res.append(n - r)
        jtj = [[sum(rw[i] * rw[j] for rw in rows) for j in range(4)] for i in range(4)]
        jtr = [sum(rw[i] * e for rw, e in zip(rows, res)) for i in range(4)]
        step = solve(jtj, [-v for v in jtr])
        cx, cy, cz, r = cx + step[0], cy + step[1], cz + step[2], r + step[3]
        if max(abs(s) for s in step) < 1e-12:
            break
    return (cx, cy, cz), r


def fmt(v):
    return f"{v:.6f}"


def xyz(p):
    return f"X({fmt(p[0])}), Y({fmt(p[1])}), Z({fmt(p[2])})"


# ---- the checks -------------------------------------------------------------------------

class Checks:
    def __init__(self, host, port, scenario):
        self.host, self.port = host, port
        s = tomllib.loads(pathlib.Path(scenario).read_text())
        a = s["artifact"][0]
        self.centre = a["center_mm"]
        self.radius = a["diameter_mm"] / 2.0
        self.ball = s["probe"]["ball_diameter_mm"] / 2.0
        self.passed = 0
        self.failed = 0

    def connect(self):
        """A client in a session; retried while the server still serves the one before."""
        for _ in range(100):
            c = Client(self.host, self.port)
            try:
                c.ok("StartSession()")
                return c
            except ProtocolViolation:
                refused = [e for e in c.events if e.kind == "!" and e.code == 8]
                c.close()
                if not refused:
                    raise
                time.sleep(0.05)
        raise ProtocolViolation("the server refused every connection")

    def run(self, name, fn):
        try:
            detail = fn()
            self.passed += 1
            print(f"ok   {name}" + (f": {detail}" if detail else ""))
        except Exception as e:  # a failed check, whatever it raised
            self.failed += 1
            print(f"FAIL {name}: {type(e).__name__}: {e}")

    @staticmethod
    def raw(c, body):
        """Send a line the grammar would not let `send` write; its transaction."""
        tag = c.next_tag()
        t = c.open[tag] = Transaction(tag)
        c.write(tag.encode() + b" " + body + b"\r\n")
        c.wait(tag)
        return t

    def start(self, c):
        c.ok("Home()")
        return c

    def session(self):
        """The measurement session: 25 points on the sphere, fitted."""
        c = self.connect()
        try:
            c.fails("StartSession()", 8)
            c.ok("ClearAllErrors()")
            v = c.ok("GetDMEVersion()", data=1).data[0].data
            if v != 'DMEVersion("1.4")':
                raise ProtocolViolation(v)
            if c.ok("GetMachineClass()", data=1).data[0].data != "GetMachineClass(CartCMM)":
                raise ProtocolViolation("machine class")
            c.ok("Home()")
            if c.ok("IsHomed()", data=1).data[0].data != "IsHomed(1)":
                raise ProtocolViolation("not homed after Home")
            tools = [d.data.strip('"') for d in c.ok("EnumTools()").data]
            if not tools:
                raise ProtocolViolation("no tool")
            c.ok(f'ChangeTool("{tools[0]}")')
            c.ok(f'FindTool("{tools[0]}")')
            c.fails('ChangeTool("NoSuchTool")', 1502)
            c.ok("ClearAllErrors()")
            action = c.ok(f'GetChangeToolAction("{tools[0]}")', data=1).data[0].data
            if not action.startswith("ChangeToolAction(Switch"):
                raise ProtocolViolation(action)
            c.ok("SetProp(Tool.PtMeasPar.Approach(2), Tool.PtMeasPar.Search(2), Tool.PtMeasPar.Retract(1))")
            c.ok("SetProp(Tool.PtMeasPar.Speed(5), Tool.GoToPar.Speed(25), Tool.GoToPar.Accel(250))")
            got = c.ok("GetProp(Tool.PtMeasPar.Approach(), Tool.PtMeasPar.Search.Act(), Tool.GoToPar.Speed())", data=1)
            vals = got.data[0].values()
            if vals != {"Tool.PtMeasPar.Approach": [2.0], "Tool.PtMeasPar.Search.Act": [2.0], "Tool.GoToPar.Speed": [25.0]}:
                raise ProtocolViolation(got.data[0].raw)
            high = c.ok("GetProp(Tool.GoToPar.Speed.Max())", data=1).data[0].values()["Tool.GoToPar.Speed.Max"][0]
            # Above the maximum: set to the maximum, warning 0504 (severity 1: no error state).
            w = c.transact(f"SetProp(Tool.GoToPar.Speed({fmt(high * 10)}))")
            if w.codes() != [504]:
                raise ProtocolViolation(f"expected 0504, got {w.errors}")
            now = c.ok("GetProp(Tool.GoToPar.Speed())", data=1).data[0].values()["Tool.GoToPar.Speed"][0]
            if now != high:
                raise ProtocolViolation(f"clamped to {now}, not {high}")
            er = c.ok("GetProp(Tool.Name())", data=1).data[0].data
            if er != f'Tool.Name("{tools[0]}")':
                raise ProtocolViolation(er)
            c.ok("OnPtMeasReport(X(), Y(), Z(), IJK(), ER())")
            cx, cy, cz = self.centre
            clear = self.radius + self.ball + 10.0
            top = (cx, cy, cz + clear)
            c.ok(f"GoTo({xyz(top)})")
            centres, radii = [], []
            for n in iso10360_normals():
                out = tuple(cc + clear * nn for cc, nn in zip(self.centre, n))
                surface = tuple(cc + self.radius * nn for cc, nn in zip(self.centre, n))
                c.ok(f"GoTo({xyz(top)})")
                c.ok(f"GoTo({xyz(out)})")
                t = c.ok(f"PtMeas({xyz(surface)}, IJK({fmt(n[0])}, {fmt(n[1])}, {fmt(n[2])}))", data=1)
                v = t.data[0].values()
                if set(v) != {"X", "Y", "Z", "IJK", "ER"}:
                    raise ProtocolViolation(t.data[0].raw)
                centres.append((v["X"][0], v["Y"][0], v["Z"][0]))
                radii.append(v["ER"][0])
                c.ok(f"GoTo({xyz(out)})")
            c.ok(f"GoTo({xyz(top)})")
            pos = c.position()
            if max(abs(a - b) for a, b in zip(pos, top)) > 0.002:
                raise ProtocolViolation(f"Get {pos} after GoTo {top}")
            c.ok("EndSession()")
            centre, r = fit_sphere(centres)
            dc = math.dist(centre, self.centre)
            dr = r - (self.radius + self.ball)
            if any(abs(e - self.ball) > 1e-9 for e in radii):
                raise ProtocolViolation(f"ER {radii[0]} is not the ball's radius {self.ball}")
            # The ideal machine's readings are exact to the encoder count (0.625 um per carriage).
            if dc > 0.002 or abs(dr) > 0.002:
                raise ProtocolViolation(f"fitted sphere {centre}, r {r}: centre off by {dc * 1e3:.3f} um, radius by {dr * 1e3:.3f} um")
            return f"{len(centres)} points, {c.lines} lines checked; fit: centre off {dc * 1e3:.3f} um, radius {r:.6f} mm ({dr * 1e3:+.3f} um)"
        finally:
            c.close()

    def error_state(self):
        """Out of reach, into air, the error state until ClearAllErrors."""
        c = self.start(self.connect())
        try:
            before = c.position()
            c.fails("GoTo(Z(500))", 2500)
            c.fails("IsHomed()", 514)
            c.fails("Get(X())", 514)
            t = c.ok("GetErrStatusE()", event=True, data=1)
            if t.data[0].data != "ErrStatus(1)":
                raise ProtocolViolation(t.data[0].raw)
            c.ok("GetXtdErrStatus()")
            c.ok("ClearAllErrors()")
            if c.ok("GetErrStatusE()", event=True, data=1).data[0].data != "ErrStatus(0)":
                raise ProtocolViolation("still in error")
            if c.position() != before:
                raise ProtocolViolation("the out-of-reach GoTo moved the machine")
            # Through the sphere, from above it to below its centre: a collision, nothing moves.
            cx, cy, cz = self.centre
            c.ok(f"GoTo({xyz((cx, cy, cz + 30))})")
            here = c.position()
            c.fails(f"GoTo({xyz((cx, cy, cz - 5))})", 2504)
            c.ok("ClearAllErrors()")
            if c.position() != here:
                raise ProtocolViolation("the colliding GoTo moved the machine")
            # Into air: 20 mm beside the sphere, nothing within the search.
            air = (cx + self.radius + 20.0, cy, cz)
            c.ok(f"GoTo({xyz((air[0] + 10, cy, cz))})")
            c.fails(f"PtMeas({xyz(air)}, IJK(1, 0, 0))", 1006)
            c.fails("IsHomed()", 514)
            c.ok("ClearAllErrors()")
            c.ok("IsHomed()", data=1)
            # Pending commands are aborted (0006) by a severe error before them.
            t1 = c.send("GoTo(Z(500))")
            t2 = c.send("IsHomed()")
            t3 = c.send("IsUserEnabled()")
            for t in (t1, t2, t3):
                c.wait(t)
            c.ok("ClearAllErrors()")
            c.ok("EndSession()")
            return None
        finally:
            c.close()

    def bad_lines(self):
        c = self.start(self.connect())
        try:
            c.write("00x01 Home()\r\n")
            line = c.read_line()
            if (line.tag, line.kind, line.code) != ("E0000", "!", 1):
                raise ProtocolViolation(f"illegal tag: {line}")
            c.ok("ClearAllErrors()")
            c.fails("GoTo(X(1)", 502, bad=True)
            c.fails("GoTo(X(1), X(2))", 502)
            c.fails("FindTool(3)", 509)
            c.fails("GoTo(X(12345678901234567))", 509, bad=True)
            c.fails("GoTo(X(1)) ", 507, bad=True)
            c.ok("ClearAllErrors()")
            # Bytes outside 32-126, and a lone LF (the client's grammar would not send them).
            for body in (b"Home(\x01)", b"Get(X(\xe9))", b"Home()\nHome()"):
                t = self.raw(c, body)
                if t.codes() != [7]:
                    raise ProtocolViolation(f"{body!r}: {t.errors}")
                c.ok("ClearAllErrors()")
            c.fails("Foo()", 507)
            c.fails("ScanOnCircle(0,0,0,4,5,6,6,0,-4,10,1,2)", 501)
            c.fails("Get(R())", 506)
            c.fails("GetErrStatusE()", 1)  # an event method with a command tag
            c.ok("ClearAllErrors()")
            # A line over 65 536 characters: refused with 0000 (information: no error state).
            t = self.raw(c, f"GoTo(X({'1' * 70000}))".encode())
            if t.codes() != [0] or t.acked:
                raise ProtocolViolation(f"long line: {t.errors}")
            c.ok("IsHomed()", data=1)
            # A tag still in use: 0001 on E0000.
            slow = c.send("GoTo(Z(200))")
            c.write(f"{slow} IsHomed()\r\n")
            c.wait(slow)
            while not any(e.tag == "E0000" and e.code == 1 for e in c.events if e.kind == "!"):
                c.read_line()
            c.ok("ClearAllErrors()")
            c.ok("EndSession()")
            return None
        finally:
            c.close()

    def abort_during_move(self):
        c = self.start(self.connect())
        try:
            cx, cy, cz = self.centre
            start = (cx + 60.0, cy, cz + 60.0)
            target = (cx - 60.0, cy, cz + 60.0)
            c.ok(f"GoTo({xyz(start)})")
            c.ok("SetProp(Tool.GoToPar.Speed(2))")
            d = c.ok("OnMoveReportE(Time(0.5), Dis(5), X(), Y(), Z())", event=True)
            daemon = d.tag
            move = c.send(f"GoTo({xyz(target)})")
            while not c.open[move].acked:
                c.read_line()
            while not any(e.tag == daemon for e in c.events):
                c.read_line()
            abort = c.send("AbortE()", event=True)
            t_move = c.open[move]
            c.wait(abort)
            if move not in c.completed or t_move.codes() != [6]:
                raise ProtocolViolation(f"the aborted GoTo: {t_move.errors}")
            c.fails("Get(X())", 514)
            c.ok("ClearAllErrors()")
            x = c.position()[0]
            if not (target[0] + 10.0 < x < start[0] - 0.5):
                raise ProtocolViolation(f"stopped at x = {x}, not between {start[0]} and {target[0]}")
            reports = [e for e in c.events if e.tag == daemon]
            c.ok(f"StopDaemon({daemon})")
            c.fails(f"StopDaemon({daemon})", 513)
            c.ok("ClearAllErrors()")
            c.ok("EndSession()")
            return f"stopped at x = {x:.3f} mm after {len(reports)} move reports"
        finally:
            c.close()

    def one_client_at_a_time(self):
        first = self.connect()
        try:
            second = socket.create_connection((self.host, self.port), timeout=10)
            data = b""
            while True:
                chunk = second.recv(4096)
                if not chunk:
                    break
                data += chunk
            second.close()
            lines = data.split(b"\r\n")
            if len(lines) != 2 or lines[1] != b"":
                raise ProtocolViolation(f"the second client got {data!r}")
            line = Line(lines[0].decode())
            if (line.tag, line.kind, line.code) != ("E0000", "!", 8):
                raise ProtocolViolation(f"the second client got {line}")
            first.ok("IsHomed()", data=1)
            first.ok("EndSession()")
            return line.raw
        finally:
            first.close()

    def leave_mid_move(self):
        c = self.start(self.connect())
        cx, cy, cz = self.centre
        c.ok("SetProp(Tool.GoToPar.Speed(2))")
        c.ok(f"GoTo({xyz((cx + 60, cy, cz + 60))})")
        tag = c.send(f"GoTo({xyz((cx - 60, cy, cz + 60))})")
        while not c.open[tag].acked:
            c.read_line()
        c.close()
        # The server is ready for the next client at once.
        c = self.connect()
        try:
            x = c.position()[0]
            c.ok("EndSession()")
            return f"the next client found the machine stopped at x = {x:.3f} mm"
        finally:
            c.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--scenario", required=True)
    a = ap.parse_args()
    ch = Checks(a.host, a.port, a.scenario)
    ch.run("measurement session, 25 points on the sphere", ch.session)
    ch.run("out of reach, collision, into air, error state", ch.error_state)
    ch.run("bad lines, unknown and unsupported commands", ch.bad_lines)
    ch.run("AbortE during a move", ch.abort_during_move)
    ch.run("one client at a time", ch.one_client_at_a_time)
    ch.run("a client leaving mid-move", ch.leave_mid_move)
    print(f"ippdme client: {ch.passed} passed, {ch.failed} failed")
    return 1 if ch.failed else 0


if __name__ == "__main__":
    sys.exit(main())
