"""The I++ DME response parser against NIST's reference responses and real servers' logs.

Real data (``../shared/external/ippdme``): every response kind of NIST's
``allResOK.res``, every line the servers of its logs sent, and lines that are
not I++ DME, refused."""
import glob
import os
import re

import pytest

from ThreePlanesWorkbench.motion.ipp_response import (IppError, Named, ResponseSyntaxError,
                                                      parse_response)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IPPDME = os.path.join(ROOT, "..", "shared", "external", "ippdme")


def nist_responses():
    """The responses of allResOK.res (separated by lines ``\\\\``, ending with ``:``)."""
    text = open(os.path.join(IPPDME, "allResOK.res")).read()
    return [line for block in text.split("\\\\") for line in block.strip().splitlines()
            if line.strip() != ":"]


def test_parser_reads_every_response_of_nist_allresok():
    lines = nist_responses()
    assert len(lines) == 100
    responses = [parse_response(line) for line in lines]
    kinds = {r.kind for r in responses}
    assert kinds == {"&", "#", "%", "!"}
    by_tag = {}
    for r in responses:
        by_tag.setdefault(r.tag, []).append(r)
    # every command's answer: & first, % last (the E0000 events stand alone)
    for tag, answer in by_tag.items():
        if tag != "E0000":
            assert answer[0].kind == "&" and answer[-1].kind == "%", tag
    assert by_tag["00401"][1].error == IppError(2, "0513", "00401 StopDaemon(E1234)",
                                                "Daemon does not exist")
    assert by_tag["00101"][1].data == (Named("", (1.0, 0.0, 0.0)),)
    assert by_tag["00301"][1].data == ("Speed", "Number")
    assert by_tag["01201"][1].data == (Named("IsHomed", (1.0,)),)
    assert by_tag["01101"][1].data == (Named("Tool.Name", ("Probe1",)),)
    volume = by_tag["01501"][1].data[0]
    assert volume.name == "Tool.CollisionVolume" and volume.args[0] == "OBB" and \
        len(volume.args) == 16
    assert len(by_tag["02001"][1].data) == 9
    assert by_tag["E0901"][1].data == (Named("ErrStatus", (0.0,)),)
    events = by_tag["E0000"]
    assert len(events) == 8 and all(r.event and r.kind == "#" for r in events)
    assert events[2].data == (Named("GoTo", (Named("Tool.A", (45.0,)), Named("Z", (-0.4003,)),
                                             Named("Y", (-0.129,)), Named("X", (12.45,)),
                                             Named("Tool.B", (4.0,)))),)
    assert events[5].data[0].args[-1] == Named("ER", (4.0,))


def test_parser_reads_every_line_real_servers_sent():
    count = 0
    for path in sorted(glob.glob(os.path.join(IPPDME, "*_Server.log"))):
        for line in open(path):
            match = re.search(r" Sent: (.*)$", line)
            if match:
                parse_response(match.group(1))
                count += 1
    assert count == 876
    # the real order of a PtMeas report is the server's: read by name, not position
    line = ("00169 # ER(3.00000), IJK(0.00000,0.00000,1.00000), X(-43.00000), Y(15.00000), "
            "Z(33.99561), Tool.A(0.00000), Tool.B(0.00000)")
    data = parse_response(line).data
    assert {v.name: v.args for v in data}["Z"] == (33.99561,)
    assert parse_response('00010 ! Error(3, 1008, "00010 GoTo(X(10000000)) : GoTo: TARGET '
                          'POINT OUT OF WORK VOLUME", "Target position out of machine volume")'
                          ).error.code == "1008"


@pytest.mark.parametrize("line", ["hello", "00001 ?", "0001 &", "00001 # X(1", "00001 % x",
                                  "00001 # X(1) Y(2)", "00001 ! Error(2, 1003)", "E00001 &"])
def test_parser_refuses_what_is_not_ipp(line):
    with pytest.raises(ResponseSyntaxError):
        parse_response(line)
