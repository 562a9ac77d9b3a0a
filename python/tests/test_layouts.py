"""The package's layouts against the layout texts that the archives themselves carry.

Each schema record of a vlayer archive holds a FIELDS table (offset, type, field) and,
for some, code tables. For every schema of every archive here: the fields and types
the text lists are the package's layout, in order; every offset the text gives,
evaluated with the counts of a real message, is where the decoder read that field; the
message ends where the text says; and the code tables are the package's.
"""

import re

import pytest
from mcap.stream_reader import StreamReader
from mcap.records import Channel, Message, Schema

from vlayer import layout as L

from conftest import FIXTURE_V1

TYPES = ("f64", "f32", "u64", "u32", "u8")
COUNT = re.compile(r"^(\d*)([A-Z])$")


def schemas_and_first_messages(path):
    """{schema name: (text, data of the channel's first message or None)}."""
    schemas, channels, firsts = {}, {}, {}
    with open(path, "rb") as stream:
        for record in StreamReader(stream, validate_crcs=True).records:
            if isinstance(record, Schema):
                schemas[record.id] = (record.name, record.data.decode("utf-8"))
            elif isinstance(record, Channel):
                channels[record.id] = schemas[record.schema_id][0]
            elif isinstance(record, Message):
                firsts.setdefault(channels[record.channel_id], bytes(record.data))
    return {name: (text, firsts.get(name)) for name, text in schemas.values()}


def documented_rows(text):
    """The FIELDS table as (offset expression, type, count symbol or None, field) rows,
    continuation lines of the meaning column left out; the end row as field None."""
    section = text.split("\nFIELDS", 1)[1].split("\n\n", 1)[0]
    rows = []
    for line in section.splitlines()[1:]:
        tokens = line.split()
        if "(end" in tokens:
            rows.append((" ".join(tokens[:tokens.index("(end")]), None, None, None))
            continue
        at = next((i for i, t in enumerate(tokens) if t in TYPES), None)
        if at is None or at == 0 or tokens[0] == "offset":
            continue
        offset = " ".join(tokens[:at])
        if tokens[at + 1:at + 2] == ["x"]:
            rows.append((offset, tokens[at], tokens[at + 2], tokens[at + 3]))
        else:
            rows.append((offset, tokens[at], None, tokens[at + 1]))
    return rows


def documented_fields(rows):
    """The fields in the package's notation: arrays T[], counts folded into them. Each
    array row must follow the u64 row of its count."""
    fields = []
    for i, (_, kind, symbol, name) in enumerate(rows):
        if name is None:
            continue
        if symbol is not None:
            assert rows[i - 1][1:] == ("u64", None, symbol), f"{name}: no count row before it"
            fields.append((name, kind + "[]"))
        elif not (kind == "u64" and COUNT.match(name)):
            fields.append((name, kind))
    return fields


def package_fields(layout):
    return [(n, "u8[]" if kind == "text" else kind) for n, kind in layout.fields]


def python_expression(expression):
    """`56 + 4N + 3Ns` -> `56 + 4*N + 3*N*s`."""
    return re.sub(r"(?<=[0-9A-Za-z])(?=[A-Za-z])", "*", expression)


def check_offsets(text, rows, layout, data):
    offsets = {}
    values = layout.decode(data, offsets)
    names = {}
    for _, _, symbol, name in rows:
        if symbol is not None:
            length = len(values[name].encode() if isinstance(values[name], str) else values[name])
            factor, letter = COUNT.match(symbol).groups()
            value, rest = divmod(length, int(factor or 1))
            assert rest == 0 and names.setdefault(letter, value) == value, (layout.name, symbol)
    size = re.search(r"\bs = (\d+)", text)
    if size:
        names["s"] = int(size.group(1))
    definitions = re.search(r"Write ([^.]*?)(?: for [^.]*)?\.", text)
    if definitions:
        for definition in definitions.group(1).split(" and "):
            letter, expression = (part.strip() for part in definition.split("="))
            names[letter] = eval(python_expression(expression), {}, dict(names))
    checked = 0
    for i, (expression, kind, symbol, name) in enumerate(rows):
        where = eval(python_expression(expression), {}, dict(names))
        if name is None:
            assert where == len(data), f"{layout.name}: the end is at {len(data)}, not {where}"
        elif symbol is not None:
            assert where == offsets[name], f"{layout.name}: {name} at {offsets[name]}, not {where}"
        elif kind == "u64" and COUNT.match(name):
            array = rows[i + 1][3]
            assert where == offsets[array + ".count"], f"{layout.name}: count of {array}"
        else:
            assert where == offsets[name], f"{layout.name}: {name} at {offsets[name]}, not {where}"
        checked += 1
    return checked


def code_table(text, title, end):
    """(code, first word) rows of a code table."""
    section = text.split(title, 1)[1].split(end, 1)[0]
    rows = []
    for line in section.splitlines()[1:]:
        tokens = line.split()
        if len(tokens) >= 2 and tokens[0].isdigit():
            rows.append((int(tokens[0]), tokens[1]))
    return rows


def archives(written):
    return [written.fixed, written.ramp, *written.chain, FIXTURE_V1]


def test_every_layout_is_the_archives_text_and_its_offsets(written):
    seen = set()
    for path in archives(written):
        for name, (text, data) in schemas_and_first_messages(path).items():
            layout = L.layout_of(name)
            assert layout is not None, f"{path}: {name} is not known to the package"
            assert text.startswith(name + " -- ")
            rows = documented_rows(text)
            assert documented_fields(rows) == package_fields(layout), f"{path}: {name}"
            assert data is not None, f"{path}: {name} has no message"
            assert check_offsets(text, rows, layout, data) == len(rows)
            seen.add(name)
    assert seen == {layout.name for layout in L.LAYOUTS.values()}, "an archive type is not covered"


def check_code_tables(texts, exactly):
    """The code tables of one archive's texts are the package's (`exactly`), or a part of
    them (an older file: a code may have been added since, with its meaning unchanged)."""
    def same(found, known):
        assert (found == known) if exactly else set(found) <= set(known), (found, known)

    events = texts["vlayer.ProtocolEvent/v1"]
    same(code_table(events, "EVENT CODES", "A code outside"), sorted(L.EVENT_KINDS.items()))
    geometry = texts.get("vlayer.Geometry/v1")
    if geometry is None:
        assert not exactly, "an archive of this build lacks /geometry"
        return
    boundaries = code_table(geometry, "BOUNDARY CODES", "PROTOCOL CODES")
    same(boundaries, [(c, n) for c, (n, _) in sorted(L.BOUNDARY_CODES.items())])
    for code, (name, sizes) in L.BOUNDARY_CODES.items():
        listed = re.search(rf"  {code}  {name}  boundary_size = (.*)", geometry).group(1)
        assert len(listed.split()) == sizes
    same(code_table(geometry, "PROTOCOL CODES", "AMPLITUDE CONVENTIONS"),
         sorted(L.PROTOCOL_CODES.items()))
    conventions = code_table(geometry, "AMPLITUDE CONVENTIONS", "A code outside")
    same([c for c, _ in conventions], sorted(L.AMPLITUDE_CONVENTIONS))


def test_code_tables_are_the_archives(written):
    for path in archives(written):
        texts = {n: t for n, (t, _) in schemas_and_first_messages(path).items()}
        check_code_tables(texts, exactly=path != FIXTURE_V1)


def test_a_message_that_does_not_fit_its_layout_is_refused():
    plate = L.layout_of("vlayer.PlateSample/v1")
    good = bytes(48)
    assert plate.decode(good)["step"] == 0
    with pytest.raises(ValueError, match="inside `gamma`"):
        plate.decode(good[:44])
    with pytest.raises(ValueError, match="4 bytes left over"):
        plate.decode(good + bytes(4))
    frame = L.layout_of("vlayer.ParticleFrame32/v1")
    # Two ids, but one position triple: the stored counts disagree with N.
    data = bytes(40) + (2).to_bytes(8, "little") + bytes(8) + (3).to_bytes(8, "little") + bytes(12)
    data += (6).to_bytes(8, "little") + bytes(24) + (0).to_bytes(8, "little")
    with pytest.raises(ValueError, match="`position` holds 3 values, but 2 particles need 6"):
        frame.decode(data)


def test_names_are_dispatched_by_type_and_version():
    assert L.layout_of("vlayer.PlateSample/v1").channel == "/plate"
    assert L.layout_of("vlayer.Velocities/v1") is None      # a newer writer's type
    assert L.layout_of("vlayer.PlateSample") is None        # unversioned: not ours
    with pytest.raises(L.UnsupportedSchemaVersion, match=r"version v2 of vlayer.PlateSample.*only v1"):
        L.layout_of("vlayer.PlateSample/v2")
    with pytest.raises(L.UnsupportedSchemaVersion):
        L.layout_of("vlayer.ParticleFrame32/vX")
