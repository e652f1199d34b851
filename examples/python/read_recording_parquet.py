"""Reads a tidebench recording's Parquet copy (`tidebench run --parquet`) with polars and compares
it with the CSV beside it, read on polars' default options: the same columns in the same order,
the same row count, every value equal (floats bit for bit, NaN equal to NaN). Prints what it
found, one `key value` line each, and exits 1 on a difference.

    python3 examples/python/read_recording_parquet.py RUN/recording-pi-table-3.parquet
"""
import math
import pathlib
import struct
import sys

import polars


def same(a, b) -> bool:
    """Two cells are equal: floats bit for bit (NaN equal to NaN), the rest by value."""
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return True
        return struct.pack("<d", a) == struct.pack("<d", b)
    return a == b and type(a) is type(b)


def differences(pq: polars.DataFrame, csv: polars.DataFrame) -> list:
    """Every column whose type or values differ: `name:why`."""
    bad = []
    for name in csv.columns:
        p, c = pq[name], csv[name]
        if p.dtype.is_integer() != c.dtype.is_integer() or p.dtype.is_float() != c.dtype.is_float():
            bad.append(f"{name}:dtype {p.dtype} vs the CSV's {c.dtype}")
            continue
        rows = [i for i, (a, b) in enumerate(zip(p.to_list(), c.to_list())) if not same(a, b)]
        if rows:
            bad.append(f"{name}:row {rows[0] + 1} of {len(rows)} rows differ")
    return bad


def main(path: str) -> int:
    parquet = pathlib.Path(path)
    pq = polars.read_parquet(parquet)
    csv = polars.read_csv(parquet.with_suffix(".csv"))
    meta = polars.read_parquet_metadata(parquet)
    print("columns_equal", pq.columns == csv.columns)
    print("parquet_rows", pq.height)
    print("csv_rows", csv.height)
    print("dtypes", ",".join(f"{n}={d}" for n, d in zip(pq.columns, pq.dtypes)))
    for key in ("scenario", "controller", "end.rows", "end.digest", "unit.y_cm", "unit.t_s"):
        print(f"meta.{key}", meta.get(key, "missing"))
    bad = differences(pq, csv) if pq.columns == csv.columns and pq.height == csv.height else ["shape"]
    print("differences", ";".join(bad) if bad else "none")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
