"""Columnar files of a streamed sweep: Parquet tables written one chunk (row group) at a time, with
each column's unit in the file's metadata.

Why Parquet (through pyarrow) and not zarr: a sweep's output is a table, one row an impact and one
column a field of mixed types (floats, the ``stuck`` flag, step counts, the ``regime`` label), and
Parquet is a table format: typed columns, one row group a chunk appended as it is finished, a
self-describing schema with per-column metadata, and one file that pandas, polars, DuckDB, Spark and
R read directly. zarr stores n-dimensional arrays of one type each (a folder of chunk files per
array), which suits the trajectories but makes the mixed table a set of loose arrays. Trajectories
have a uniform shape here (2·samples points an impact), so they are Parquet columns of fixed-size
lists, one row an impact, in the same format as the rest.

Columns are written by name from whatever arrays a chunk holds (``table``): a new result field
flows through. Its unit comes from :data:`UNITS`; a field missing there is written with the unit
``"unknown"`` (tests/test_sweep.py checks that every result field has one).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..physics.results import UNITS as RESULT_UNITS

if TYPE_CHECKING:
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

#: The unit of every column: every result field's (dynamics.physics.results.UNITS), the impact's
#: index and the contact time by quadrature.
UNITS = {**RESULT_UNITS, "impact": "", "contact_time_quadrature": "s"}
#: The key of the file-level metadata (JSON): units, conventions and what the caller adds.
METADATA_KEY = b"jkr-impact"


def unit(name: str) -> str:
    return UNITS.get(name, "unknown")


def table(columns: Mapping[str, np.ndarray]) -> pa.Table:
    """A pyarrow Table of ``columns`` (1-D arrays, or 2-D for fixed-size lists), each field
    carrying its unit."""
    import pyarrow as pa

    arrays, fields = [], []
    for name, values in columns.items():
        values = np.asarray(values)
        if values.ndim == 2:
            flat = pa.array(np.ascontiguousarray(values).reshape(-1))
            array = pa.FixedSizeListArray.from_arrays(flat, values.shape[1])
        else:
            array = pa.array(values)
        arrays.append(array)
        fields.append(pa.field(name, array.type, metadata={"unit": unit(name)}))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def write(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """One chunk's table as a whole file, written under a temporary name and renamed into place."""
    import pyarrow.parquet as pq

    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    arrow_table = table(columns)
    pq.write_table(arrow_table, temporary, compression="none", use_dictionary=labels(arrow_table))
    os.replace(temporary, path)


def labels(arrow_table: pa.Table) -> list[str]:
    """The string columns (``regime``): dictionary-encoded. The numbers are not: their values
    hardly repeat, and trying a dictionary on them took two thirds of the writing (measured)."""
    import pyarrow as pa

    return [f.name for f in arrow_table.schema if pa.types.is_string(f.type)]


def check_readable(path: Path) -> None:
    """Raise unless ``path`` is a whole Parquet file (its footer and schema read)."""
    import pyarrow.parquet as pq

    pq.read_metadata(path)


def read(path: Path) -> pa.Table:
    import pyarrow.parquet as pq

    return pq.read_table(path)


def numpy_columns(arrow_table: pa.Table) -> dict[str, np.ndarray]:
    """The table's 1-D columns as numpy arrays (fixed-size lists left out)."""
    import pyarrow as pa

    return {
        name: column.to_numpy()
        for name, column in zip(arrow_table.column_names, arrow_table.columns)
        if not pa.types.is_fixed_size_list(column.type)
    }


class Stream:
    """A Parquet file appended a table (one row group) at a time; the file-level metadata holds
    the units of every column and ``metadata`` (JSON), set when the first table comes."""

    def __init__(self, path: Path, metadata: dict):
        self.path, self.metadata, self.rows = Path(path), metadata, 0
        self.writer: pq.ParquetWriter | None = None

    def append(self, arrow_table: pa.Table) -> None:
        import pyarrow.parquet as pq

        if self.writer is None:
            units = {name: unit(name) for name in arrow_table.column_names}
            described = json.dumps({"units": units} | self.metadata, sort_keys=True).encode()
            schema = arrow_table.schema.with_metadata({METADATA_KEY: described})
            self.writer = pq.ParquetWriter(
                self.path, schema, compression="zstd", use_dictionary=labels(arrow_table)
            )
        self.writer.write_table(
            arrow_table.replace_schema_metadata(self.writer.schema.metadata),
            row_group_size=max(1, arrow_table.num_rows),
        )
        self.rows += arrow_table.num_rows

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


class CsvTable:
    """A CSV file of every impact, written a chunk at a time; its header names each column's
    unit."""

    def __init__(self, path: Path):
        self.path = path
        self.writer: pcsv.CSVWriter | None = None

    def append(self, arrow_table: pa.Table) -> None:
        import pyarrow.csv as pcsv

        named = arrow_table.rename_columns([headed(n) for n in arrow_table.column_names])
        if self.writer is None:
            self.writer = pcsv.CSVWriter(self.path, named.schema)
        self.writer.write_table(named)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def headed(name: str) -> str:
    """A CSV header: the column's name and its unit, e.g. ``v_impact [m/s]``."""
    symbol = unit(name)
    return f"{name} [{symbol}]" if symbol not in ("", "1") else name
