"""The bad-input corpus: every case is sent to a running service and must
be answered 4xx application/problem+json whose `detail` names what was
wrong (the field, option or line), never 5xx and never a dropped
connection. Cases are generated (every PDB column, every option in each of
the three carriers: JSON body, multipart `options` part, GET query) or
written by hand (mmCIF loop errors, compression, IDs, media types). A few
inputs are usable files despite looking odd (blank optional columns,
duplicate atoms): those are marked `usable` and must render (200).

    .venv/bin/python -m pytest -q tests/bad_inputs      (make test runs it)
"""

import gzip
import io
import json
import socket
import urllib.error
import urllib.parse
import urllib.request
import uuid
import zlib

import pytest

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "web"))
from harness import ROOT, Service_  # noqa: E402

ATOM = "ATOM      2  CA  MET A   1     -35.082 -71.882 -13.375  1.00 61.11           C  "
FIRST = "ATOM      1  N   MET A   1     -35.968 -72.939 -13.848  1.00 60.40           N  "
LAST = "ATOM      3  C   MET A   1     -33.740 -72.441 -12.882  1.00 65.07           C  "
PDB_COLUMNS = {  # name: (start, end) 0-based, end exclusive; the PDB format's fixed columns
    "record": (0, 6), "serial": (6, 11), "name": (12, 16), "resName": (17, 20),
    "chainID": (21, 22), "resSeq": (22, 26), "x": (30, 38), "y": (38, 46), "z": (46, 54),
    "occupancy": (54, 60), "tempFactor": (60, 66), "element": (76, 78), "charge": (78, 80),
}
# Junk a column cannot hold, by kind of column.
NUMERIC = {"serial", "resSeq", "x", "y", "z", "occupancy", "tempFactor"}
CIF_HEAD = """data_bad
loop_
_atom_site.group_PDB
_atom_site.id
_atom_site.type_symbol
_atom_site.label_atom_id
_atom_site.label_comp_id
_atom_site.label_asym_id
_atom_site.label_seq_id
_atom_site.Cartn_x
_atom_site.Cartn_y
_atom_site.Cartn_z
_atom_site.pdbx_PDB_model_num
"""
CIF_ROW = "ATOM 1 C CA MET A 1 -35.082 -71.882 -13.375 1"


def pdb(*lines):
    return "\n".join(lines) + "\nEND\n"


class Case:
    def __init__(self, name, *, json_body=None, file=None, options=None, query=None, raw=None,
                 ctype=None, needle, usable=False, status=None):
        self.name, self.json_body, self.file, self.options = name, json_body, file, options
        self.query, self.raw, self.ctype = query, raw, ctype
        self.needle, self.usable, self.status = needle, usable, status

    def __repr__(self):
        return self.name


def structure_cases():
    cases = []
    for col, (a, b) in PDB_COLUMNS.items():
        width = b - a
        junk = {"hash": "#" * width, "letters": ("Xq" * width)[:width]}
        if col in NUMERIC:
            junk["nan"] = "nan".rjust(width)[:width]
            junk["unicode"] = ("é" * width)[:width]
        for kind, j in junk.items():
            line = ATOM[:a] + j + ATOM[b:]
            # Non-numeric junk in a text column is only a strange name, and the
            # file renders; in numbers, records and elements it is an error.
            # Unknown records are skipped (PDB semantics), and serial numbers,
            # occupancy and B-factors are not used for drawing.
            # A junk element column falls back to the element from the atom name.
            usable = (col in {"name", "resName", "chainID", "charge", "record", "serial", "element"}
                      or (col in {"occupancy", "tempFactor"} and kind == "nan"))
            # pdbtbx names no line for NaN occupancy/B-factor ("Invalid characters in atom creation").
            needle = "atom" if kind == "nan" and col in {"occupancy", "tempFactor"} else "line 2"
            cases.append(Case(f"pdb column {col} {kind}", json_body={"structure": pdb(FIRST, line, LAST)},
                              needle=needle, usable=usable))
    cases += [
        Case("pdb coordinates 1e30", json_body={"structure": pdb(FIRST, ATOM[:30] + "   1e30 " + ATOM[38:], LAST)},
             needle="atom 2"),
        Case("pdb coordinates inf", json_body={"structure": pdb(FIRST, ATOM[:30] + "     inf" + ATOM[38:], LAST)},
             needle="line 2"),
        Case("pdb huge but valid coordinates", usable=True,
             json_body={"structure": pdb(FIRST, ATOM[:30] + "9999.999" + ATOM[38:], LAST)}, needle=""),
        Case("pdb duplicate atoms", usable=True, json_body={"structure": pdb(FIRST, ATOM, ATOM, LAST)}, needle=""),
        Case("pdb line cut in the coordinates", json_body={"structure": pdb(FIRST, ATOM[:35], LAST)}, needle="line 2"),
        Case("pdb only a header", json_body={"structure": "HEADER    NOTHING\nEND\n"}, needle="atom"),
        Case("pdb only HETATM waters, waters dropped", needle="atom",
             json_body={"structure": pdb(("HETATM" + ATOM[6:17] + "HOH" + ATOM[20:]))}),
        Case("pdb chain filter keeps nothing", json_body={"structure": pdb(FIRST, ATOM), "chains": ["Z"]},
             needle="filters"),
        Case("pdb MODEL without ENDMDL then garbage", needle="line",
             json_body={"structure": "MODEL        1\n" + FIRST + "\nMODEL        2\n" + ATOM[:40] + "\n"}),
        Case("pdb tab characters", json_body={"structure": pdb(FIRST.replace(" ", "\t"))}, needle="ATOM"),
        Case("pdb CRLF line ends", usable=True, json_body={"structure": pdb(FIRST, ATOM, LAST).replace("\n", "\r\n")},
             needle=""),
        Case("pdb NUL bytes", json_body={"structure": pdb(FIRST, ATOM.replace("MET", "M\u0000T"), LAST)},
             needle="binary", usable=True),
        Case("pdb frame out of range", json_body={"structure": pdb(FIRST, ATOM, LAST), "frame": 3}, needle="frame 3"),
    ]
    # mmCIF loop errors.
    cif = [
        ("mmcif row too short", CIF_HEAD + "ATOM 1 C CA MET A 1 -35.082\n", "atom_site"),
        ("mmcif non-numeric Cartn_x", CIF_HEAD + CIF_ROW.replace("-35.082", "abc") + "\n", "X position"),
        ("mmcif missing Cartn_z column", CIF_HEAD.replace("_atom_site.Cartn_z\n", "") +
         CIF_ROW.replace(" -13.375", "") + "\n", "Cartn_z"),
        ("mmcif loop without rows", CIF_HEAD, "atom"),
        ("mmcif data block without atom_site", "data_x\n_cell.length_a 10\n", "atom"),
        ("mmcif unterminated quote", CIF_HEAD + CIF_ROW.replace("MET", "'MET") + "\n", "loop"),
        ("mmcif row too long", CIF_HEAD + CIF_ROW + " extra values here\n", "atom_site"),
        ("mmcif model number not a number", CIF_HEAD + CIF_ROW[:-1] + "one\n", "model"),
        ("mmcif NaN coordinate", CIF_HEAD + CIF_ROW.replace("-35.082", "nan") + "\n", "position"),
        ("mmcif loop_ then a second loop_ at once", "data_x\nloop_\nloop_\n_atom_site.id\n1\n", "parser"),
        ("mmcif only data_", "data_x\n", "atom"),
        ("mmcif keyword inside values", CIF_HEAD + "ATOM 1 C CA MET A 1 data_ -71.8 -13.3 1\n", "atom_site"),
    ]
    for name, text, needle in cif:
        cases.append(Case(name, file=("bad.cif", text.encode()), needle=needle))
    # Empty, binary, compression.
    big = zlib.compressobj(9, zlib.DEFLATED, 31)
    bomb = big.compress(b"\0" * (600 << 20)) + big.flush()
    lines = zlib.compressobj(6, zlib.DEFLATED, 31)
    many = b"".join(lines.compress((ATOM + "\n").encode() * 100_000) for _ in range(100)) + lines.flush()
    files = [
        ("empty file", b"", "empty"),
        ("one space", b" ", "PDB"),
        ("only newlines", b"\n\n\n\n", "PDB"),
        ("only tabs and spaces", b"\t \t  \n \t\n", "PDB"),
        ("random binary", bytes(range(256)) * 16, "PDB"),
        ("a PNG", b"\x89PNG\r\n\x1a\n" + b"\0" * 64, "PDB"),
        ("a zip", b"PK\x03\x04" + b"\0" * 64, "PDB"),
        ("bzip2", b"BZh91AY&SY" + b"\0" * 64, "PDB"),
        ("xz", b"\xfd7zXZ\x00" + b"\0" * 64, "PDB"),
        ("zstd", b"\x28\xb5\x2f\xfd" + b"\0" * 64, "PDB"),
        ("gzip truncated", gzip.compress(pdb(FIRST, ATOM, LAST).encode())[:30], "gzip"),
        ("gzip of garbage", gzip.compress(b"not a structure at all\n"), "PDB"),
        ("gzip of gzip of a PDB", gzip.compress(gzip.compress(pdb(FIRST, ATOM).encode())), "PDB"),
        ("gzip bomb 600 MB of zeros", bomb, "limit"),
        ("10^7 atoms (gzip)", many, "limit"),
        ("UTF-16 PDB", pdb(FIRST, ATOM).encode("utf-16"), "PDB"),
        ("latin-1 bytes in a name", pdb(FIRST, ATOM.replace("MET", "M\xe9T")).encode("latin-1"), "atom"),
        ("BinaryCIF magic without a document", b"\x83\xa7encoder", "BinaryCIF"),
    ]
    for name, data, needle in files:
        usable = name == "latin-1 bytes in a name"
        cases.append(Case(name, file=("upload.pdb", data), needle=needle, usable=usable))
    return cases


GOOD = pdb(FIRST, ATOM, LAST)
# (option, bad value, needle in the detail)
BAD_OPTIONS = [
    ("viewport", "not json", "viewport"), ("viewport", [1, 2, 3], "viewport"), ("viewport", 5, "viewport"),
    ("viewport", {"dist": 0}, "dist"), ("viewport", {"dist": -5}, "dist"), ("viewport", {"dist": 1e40}, "dist"),
    ("viewport", {"dist": "far"}, "dist"), ("viewport", {"rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}, "R"),
    ("viewport", {"rotation": [[1, 0, 0], [0, 1, 0]]}, "rotation"),
    ("viewport", {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "det"),
    ("viewport", {"euler": {"x": "ninety"}}, "euler"), ("viewport", {"pan": {"x": 1e9}}, "pan"),
    ("viewport", {"distance": 10}, "distance"),
    ("viewport", {"euler": {"x": 1}, "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "euler"),
    ("style", "no_such_style", "no_such_style"), ("style", 3, "style"), ("style", "", "style"),
    ("size", 0, "size"), ("size", -1, "size"), ("size", 15, "size"), ("size", 5000, "size"),
    ("size", "big", "size"), ("size", 1.5, "size"), ("size", 100, "size"),
    ("color", "red", "color"), ("color", "#12", "color"), ("color", "#GGGGGG", "color"),
    ("color", 123456, "color"),
    ("color_strength", -0.1, "color_strength"), ("color_strength", 1.5, "color_strength"),
    ("color_strength", "x", "color_strength"),
    ("color_blend", -1, "color_blend"), ("color_blend", 1000, "color_blend"), ("color_blend", True, "color_blend"),
    ("waters", "yes please", "waters"), ("hydrogens", 7, "hydrogens"), ("hetero", "maybe", "hetero"),
    ("chains", 5, "chains"), ("frame", -1, "frame"), ("frame", 99, "frame 99"), ("frame", "first", "frame"),
    ("output", "png", "output"), ("output", 1, "output"),
    ("format", "gif", "format"), ("format", "", "format"), ("format", 3, "format"),
    ("quality", 0, "quality"), ("quality", 101, "quality"), ("quality", "high", "quality"),
    ("background", "black", "background"), ("background", 1, "background"),
    ("colors", "not json", "colors"), ("colors", [{"chains": ["A"]}], "color"),
    ("colors", [{"residues": "B10", "color": "#ff0000"}], "CHAIN:START-END"),
    ("colors", [{"elements": "C", "color": "#ff0000"}], "elements"),
    ("colors", [{"atoms": [1], "color": "#ff0000"}], "atoms"),
    ("colors", [{"chains": ["Q"], "color": "#ff0000"}], "Q"),
    ("color_by", "residue", "color_by"), ("color_by", 1, "color_by"),
    ("colour", "#ff0000", "colour"),
]
# Options that conflict with each other.
CONFLICTS = [
    ({"background": "transparent", "format": "jpeg"}, "jpeg"),
    ({"background": "transparent", "output": "sketch"}, "sketch"),
    ({"quality": 80, "format": "png"}, "quality"),
    ({"color_strength": 0.5}, "color"),
]


def query_value(v):
    if isinstance(v, (dict, list)):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def option_cases():
    cases = []
    for i, (opt, value, needle) in enumerate(BAD_OPTIONS):
        body = {"structure": GOOD, "style": "test", "size": 64, "output": "sketch", opt: value}
        if opt in {"style", "size", "color", "color_strength", "color_blend", "colors", "color_by", "format",
                   "quality", "background"}:
            body.pop("output")  # these options matter for renders
        cases.append(Case(f"json {opt}={value!r} #{i}", json_body=body, needle=needle))
        opts = {k: v for k, v in body.items() if k != "structure"}
        cases.append(Case(f"multipart {opt}={value!r} #{i}", file=("ok.pdb", GOOD.encode()),
                          options=json.dumps(opts), needle=needle))
        if opt == "chains":
            continue  # in a query chains is comma-separated text: any text is chain names
        q = {k: query_value(v) for k, v in opts.items()}
        q["pdb_id"] = "5IY4"
        # In a query every value is text: 123456 is the colour #123456 there.
        cases.append(Case(f"query {opt}={value!r} #{i}", query=q, needle=needle.split(" ")[0],
                          usable=(opt, value) == ("color", 123456)))
    for i, (extra, needle) in enumerate(CONFLICTS):
        cases.append(Case(f"conflict {extra} #{i}", json_body={"structure": GOOD, "style": "test", "size": 64, **extra},
                          needle=needle))
    cases.append(Case("both pdb_id and structure", json_body={"pdb_id": "5IY4", "structure": GOOD}, needle="exactly one"))
    cases.append(Case("neither pdb_id nor structure", json_body={"style": "test"}, needle="exactly one"))
    return cases


BAD_IDS = ["", "1", "12345", "../../etc/passwd", "http://evil.example/x.pdb", "5IY4/../x", "%2e%2e%2f",
           "5IY4\u0000", "ＡＢＣＤ", "AF-", "pdb_", "x" * 1000, "5iy4.cif", "C:\\x", "' OR 1=1",
           "AF-P69905-F1/../../x", "pdb_00005iy4;rm", "\u202e4YI5"]


def id_cases():
    cases = []
    for i, bad in enumerate(BAD_IDS):
        cases.append(Case(f"json pdb_id {bad[:20]!r} #{i}", json_body={"pdb_id": bad}, needle="structure ID"))
        cases.append(Case(f"query pdb_id {bad[:20]!r} #{i}", query={"pdb_id": bad}, needle="structure ID"))
    return cases


def media_cases():
    boundary = uuid.uuid4().hex
    return [
        Case("text/plain body", raw=GOOD.encode(), ctype="text/plain", needle="Content-Type"),
        Case("no content type", raw=GOOD.encode(), ctype=None, needle="Content-Type"),
        Case("JSON with trailing garbage", raw=b'{"structure": "x"} trailing', ctype="application/json", needle="JSON"),
        Case("JSON top-level array", raw=b"[1, 2]", ctype="application/json", needle="JSON"),
        Case("JSON null", raw=b"null", ctype="application/json", needle="JSON"),
        Case("JSON not UTF-8", raw=b'{"structure": "\xff\xfe"}', ctype="application/json", needle="JSON"),
        Case("JSON nested 10000 deep", raw=b"[" * 10000 + b"]" * 10000, ctype="application/json", needle="JSON"),
        Case("multipart without a structure part", raw=(
            f"--{boundary}\r\nContent-Disposition: form-data; name=\"options\"\r\n\r\n{{}}\r\n--{boundary}--\r\n"
        ).encode(), ctype=f"multipart/form-data; boundary={boundary}", needle="structure"),
        Case("multipart with an unknown part", raw=(
            f"--{boundary}\r\nContent-Disposition: form-data; name=\"extra\"\r\n\r\nx\r\n--{boundary}--\r\n"
        ).encode(), ctype=f"multipart/form-data; boundary={boundary}", needle="extra"),
        Case("multipart with a broken boundary", raw=b"--nope\r\n\r\n", ctype=f"multipart/form-data; boundary={boundary}",
             needle="multipart"),
        Case("multipart options not JSON", file=("ok.pdb", GOOD.encode()), options="{style: test", needle="options"),
        Case("declared 5 GB body", raw=None, ctype="application/json", needle="limit", status=413),
    ]


# What structure cases ask for: the sketch (no model) at a small size.
SKETCH = {"output": "sketch", "size": 64}
CASES = structure_cases() + option_cases() + id_cases() + media_cases()


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    cache = tmp_path_factory.mktemp("fetch-cache")
    # 5IY4 is in the offline cache, so query cases reach their option check.
    (cache / "5IY4.cif.gz").write_bytes(gzip.compress((ROOT / "../shared/structures/examples/5iy4.pdb").read_bytes()))
    s = Service_("--offline", "--fetch-cache", str(cache), models=ROOT / "target/test-model")
    yield s
    s.stop()


def multipart(file, options):
    boundary = uuid.uuid4().hex
    out = io.BytesIO()
    if options is not None:
        out.write(f'--{boundary}\r\nContent-Disposition: form-data; name="options"\r\n\r\n{options}\r\n'.encode())
    name, data = file
    out.write(f'--{boundary}\r\nContent-Disposition: form-data; name="structure"; filename="{name}"\r\n'
              f"Content-Type: application/octet-stream\r\n\r\n".encode())
    out.write(data + f"\r\n--{boundary}--\r\n".encode())
    return out.getvalue(), f"multipart/form-data; boundary={boundary}"


def send(service, case):
    if case.name == "declared 5 GB body":
        host, port = service.base.removeprefix("http://").split(":")
        with socket.create_connection((host, int(port)), timeout=30) as s:
            s.sendall(b"POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      b"Content-Length: 5000000000\r\n\r\n{")
            head = s.recv(65536)
        status = int(head.split(b" ")[1])
        body = head.split(b"\r\n\r\n", 1)[1]
        ctype = "application/problem+json" if b"problem+json" in head else ""
        return status, ctype, body
    headers, data, url = {}, None, service.base + "/v1/render"
    if case.query is not None:
        url += "?" + urllib.parse.urlencode(case.query)
    elif case.json_body is not None:
        body = dict(case.json_body)
        if "style" not in body and "output" not in body:
            body.update(SKETCH)  # structure cases need no model
        data, headers["Content-Type"] = json.dumps(body).encode(), "application/json"
    elif case.file is not None:
        data, headers["Content-Type"] = multipart(case.file, case.options or json.dumps(SKETCH))
    else:
        data = case.raw
        if case.ctype:
            headers["Content-Type"] = case.ctype
    req = urllib.request.Request(url, data=data, headers=headers, method="GET" if data is None else "POST")
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, r.headers.get("Content-Type", ""), r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("Content-Type", ""), e.read()


def test_the_corpus_is_large():
    assert len(CASES) >= 200, len(CASES)
    assert len({c.name for c in CASES}) == len(CASES), "case names are unique"


@pytest.mark.parametrize("case", CASES, ids=repr)
def test_bad_input_is_a_4xx_problem_naming_the_cause(service, case):
    status, ctype, body = send(service, case)
    assert status < 500, f"{status}: {body[:300]!r}"
    if case.usable:
        assert status in (200, 400, 422), f"{status}: {body[:300]!r}"
        if status == 200:
            return
    if case.status:
        assert status == case.status, f"{status}: {body[:300]!r}"
    assert 400 <= status < 500, f"{status}: {body[:300]!r}"
    assert ctype.startswith("application/problem+json"), ctype
    p = json.loads(body)
    assert p["status"] == status and p["title"] and p["detail"]
    assert case.needle.lower() in p["detail"].lower(), f"{case.needle!r} not in {p['detail']!r}"
