"""Reads the units of an `analyze run` report back as a user would.

Usage: read_units.py DIR NAME...

For each table NAME: the unit and description of every column from the Arrow field
metadata of DIR/NAME.parquet (pyarrow), the units pandas finds in `DataFrame.attrs`,
the columns of DIR/NAME.csv read by pandas and by polars without options, and the
sidecar DIR/NAME.units.csv read by pandas. Checks that they agree and prints, as JSON,
{NAME: {"fields": {column: [unit, description]}, "rows": n}}.
"""

import json
import sys

import pandas as pd
import polars as pl
import pyarrow.parquet as pq


def main():
    folder, names = sys.argv[1], sys.argv[2:]
    out = {}
    for name in names:
        parquet = f"{folder}/{name}.parquet"
        schema = pq.read_schema(parquet)
        fields = {}
        for field in schema:
            meta = field.metadata or {}
            assert b"unit" in meta and b"description" in meta, (name, field.name, meta)
            fields[field.name] = [meta[b"unit"].decode(), meta[b"description"].decode()]
        # pq.read_table keeps the field metadata too.
        table = pq.read_table(parquet)
        for field in table.schema:
            assert field.metadata == schema.field(field.name).metadata, (name, field.name)
        # ... and the file's metadata shows the units as well.
        shown = table.schema.metadata or {}
        assert shown.get(b"unit_system") in (b"si", b"reduced"), (name, shown)
        assert json.loads(shown[b"units"]) == {c: u for c, (u, _) in fields.items()}, name
        frame = pd.read_parquet(parquet)
        attrs = frame.attrs
        assert attrs["units"] == {c: u for c, (u, _) in fields.items()}, (name, attrs)
        assert attrs["descriptions"] == {c: d for c, (_, d) in fields.items()}, name
        assert attrs["unit_system"] in ("si", "reduced"), attrs
        csv = f"{folder}/{name}.csv"
        plain = pd.read_csv(csv)
        assert list(plain.columns) == schema.names, (name, list(plain.columns))
        assert len(plain) == len(frame), name
        assert pl.read_csv(csv).columns == schema.names, name
        sidecar = pd.read_csv(f"{folder}/{name}.units.csv", keep_default_na=False)
        assert list(sidecar.columns) == ["column", "unit", "meaning"], sidecar.columns
        assert list(sidecar["column"]) == schema.names, name
        for column, unit, meaning in sidecar.itertuples(index=False):
            assert [unit, meaning] == fields[column], (name, column, unit, meaning)
        out[name] = {"fields": fields, "rows": len(frame)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
