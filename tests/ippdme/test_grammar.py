#!/usr/bin/env python3
"""The client's grammar (ippdme.lark) against NIST's response files and lines it must refuse.

    test_grammar.py      prints `N passed, N failed`; exits 1 on a failure
"""

import pathlib
import sys

from lark.exceptions import LarkError

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from client import ERRORS, GRAMMAR, Line, ProtocolViolation  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parents[1] / "data" / "ippdme"

# NIST's responses that the grammar of 6.1.4.2 does not produce: a bare parenthesised list
# (AlignPart's and AlignTool's data) and CollisionVolume's OBB keyword among numbers.
NOT_GRAMMAR = ("00101 #", "00102 #", "01501 #")


def response_lines(name):
    for raw in (DATA / name).read_text().split("\n"):
        raw = raw.rstrip("\r")
        if len(raw) >= 7 and raw[5] == " ":
            yield raw


def main():
    passed = failed = 0

    def check(ok, what):
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print(f"FAIL {what}")

    for raw in response_lines("allResOK.res"):
        try:
            GRAMMAR.parse(raw, start="response")
            check(not raw.startswith(NOT_GRAMMAR), f"{raw} should not parse")
        except LarkError:
            check(raw.startswith(NOT_GRAMMAR), f"allResOK.res: {raw}")
    for raw in response_lines("errorResponses.res"):
        try:
            GRAMMAR.parse(raw, start="response")
            code = int(raw.split(",")[1])
            sev = int(raw.split("(")[1].split(",")[0])
            check(ERRORS[code][0] == sev, f"errorResponses.res: severity of {raw}")
        except (LarkError, KeyError, ValueError) as e:
            check(False, f"errorResponses.res: {raw}: {e}")
    for bad in [
        "00001 #X(3)",
        "00001 & ",
        "0001 &",
        "00001 $ X(3)",
        "00001 # X(3) ",
        "00001 # X(1.2.3)",
        "00001 # X(12345678901234567)",
        "00001 # X(17.2E1234)",
        '00001 ! Error(1, 512, "me", "No daemons are active")',
        '00001 ! Error(01, 0512, "me", "No daemons are active")',
        '00001 ! Error(1, 0512, "me")',
        '00001 # ""',
        "00001 # IsHomed(0)\r",
    ]:
        try:
            Line(bad)
            check(False, f"{bad!r} should be refused")
        except ProtocolViolation:
            check(True, bad)
    for good in [
        "00001 &",
        "E0000 %",
        "00009 # X(10.000000), Y(20.000000), Z(2.000000)",
        '00051 # DMEVersion("1.4")',
        '00003 ! Error(3, 2500, "GoTo", "Machine limit encountered [Move Out Of Limits]")',
        '00014 # "Stylus1"',
        "00015 # Tool.PtMeasPar.Speed(100.000000), Tool.PtMeasPar.Retract(2.000000)",
    ]:
        try:
            Line(good)
            check(True, good)
        except ProtocolViolation as e:
            check(False, f"{good!r}: {e}")
    print(f"ippdme grammar: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
