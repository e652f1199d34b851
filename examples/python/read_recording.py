"""Reads a tidebench recording with pandas and polars on their default options and prints what
they found, one `key value` line each; exits 1 when a column that should be numeric is not.

    python3 examples/python/read_recording.py RUN/recording-pi-table-3.csv

The end record (rows, last t_s, digest) is in the sidecar RUN/recording-pi-table-3.end.json, so
the CSV holds only its header and its rows.
"""
import json
import pathlib
import sys

import pandas
import polars

TEXT_COLUMNS = {"health", "watchdog"}


def main(path: str) -> int:
    csv = pathlib.Path(path)
    end = json.loads(csv.with_suffix(".end.json").read_text())
    bad = []
    df = pandas.read_csv(csv)
    for name, dtype in df.dtypes.items():
        if name not in TEXT_COLUMNS and not pandas.api.types.is_numeric_dtype(dtype):
            bad.append(f"pandas:{name}:{dtype}")
    doubled = (df.t_s * 2).iloc[-1]
    print("pandas_rows", len(df))
    print("pandas_t_s_dtype", df.t_s.dtype)
    print("pandas_last_t_s_doubled", doubled)
    pl = polars.read_csv(csv)
    for name, dtype in zip(pl.columns, pl.dtypes):
        if name not in TEXT_COLUMNS and not dtype.is_numeric():
            bad.append(f"polars:{name}:{dtype}")
    print("polars_rows", pl.height)
    print("polars_t_s_dtype", pl["t_s"].dtype)
    print("end_rows", end["rows"])
    print("end_last_t_s", end["last_t_s"])
    print("non_numeric", ",".join(bad) if bad else "none")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
