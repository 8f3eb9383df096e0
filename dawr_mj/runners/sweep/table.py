"""The results table of a sweep: one row per (point, compensator), streamed to disk as it grows.

Columns: `point_id`, one column per axis key (named by the key), `compensator` (the scenario's
compensators and `unsaturated`, the twin), `status` (`ok`, `diverged` or `error`), `error` (the
message, null when ok), `condition_11` (whether the point's setup meets the paper's over-range
condition (11), `dawr_mj.analysis.margins`; the same on every row of a point, null for an error), then
every metric of `dawr_mj.analysis.metrics.METRICS`: named by the metric for a
single output and `METRIC.OUTPUT` per output otherwise (e.g. `overshoot.joint3`). A diverged row
keeps the metrics of its finite part; an error row has null metrics. No timing is stored, so the
same spec gives a byte-identical table whatever the executor, the worker count or the order in
which runs finished.

On disk (DIR): every finished chunk of runs is one file `parts/*.parquet`, written atomically, so
an interrupted sweep keeps what finished. Every file carries the sweep's fingerprint and a digest
of its rows (Parquet key-value metadata): a resume uses a file only if it provably is this sweep's
and intact (`ResultStore.problems` names the others, one line each). `compact` merges
`results.parquet` and the parts into a new `results.parquet`, then removes the parts; rows of
points the spec no longer has are left out, so the table always is the spec's. Its rows follow
the grid: the points in the spec's table order (`SweepSpec.table_order`: by axis values, first
axis slowest), each point's rows in the scenario's compensator order, the twin last.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from dawr_mj.analysis.metrics import METRICS
from dawr_mj.artifacts import parquet_bytes, require_regular, write_atomic
from dawr_mj.errors import NotRegularFile, Problem, ScenarioError

RESULTS = "results.parquet"
PARTS = "parts"


def metric_columns(output_names: list[str] | tuple[str, ...]) -> list[str]:
    """Metric-major column names: `overshoot, ...` for one output, `overshoot.OUT, ...` for more."""
    if len(output_names) == 1:
        return list(METRICS)
    return [f"{metric}.{name}" for metric in METRICS for name in output_names]


def axis_type(values: list[Any]) -> pa.DataType:
    """float64 for numbers, bool, string for strings; anything else is stored as JSON text."""
    if values and all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if values and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def axis_cell(value: Any, kind: pa.DataType) -> Any:
    """A point's value as stored in its axis column of type `kind` (see `axis_type`)."""
    if kind == pa.string() and not isinstance(value, str):
        return json.dumps(value, sort_keys=True, allow_nan=True)
    if kind == pa.float64():
        return float(value)
    return value


CONDITION_11 = "condition_11"
"""The column saying whether a point meets condition (11) (`analysis.margins.Margins.condition_11`)."""


class TableLayout:
    """The column set of one sweep: fixed before any run so every part file agrees."""

    def __init__(self, axes: dict[str, pa.DataType], output_names: tuple[str, ...]):
        self.axes = dict(axes)
        self.metrics = metric_columns(output_names)

    @property
    def schema(self) -> pa.Schema:
        fields = [pa.field("point_id", pa.string(), nullable=False)]
        fields += [pa.field(key, kind) for key, kind in self.axes.items()]
        fields += [pa.field("compensator", pa.string(), nullable=False),
                   pa.field("status", pa.string(), nullable=False),
                   pa.field("error", pa.string()),
                   pa.field(CONDITION_11, pa.bool_())]
        fields += [pa.field(name, pa.float64()) for name in self.metrics]
        return pa.schema(fields)

    def table(self, rows: list[dict]) -> pa.Table:
        """Rows as a table; metric columns a point has beyond the layout (other outputs) are kept."""
        schema = self.schema
        extra = sorted({k for row in rows for k in row} - set(schema.names))
        for name in extra:
            schema = schema.append(pa.field(name, pa.float64()))
        return pa.Table.from_pylist(rows, schema=schema)


FINGERPRINT_KEY = b"dawr_mj.sweep"
"""Parquet key-value metadata: the fingerprint of the sweep that wrote the file (`SweepJob.fingerprint`)."""
DIGEST_KEY = b"dawr_mj.rows"
"""Parquet key-value metadata: `rows_digest` of the rows as written, so a damaged file is told apart."""


class DamagedFile(Exception):
    """A results file on disk that this sweep may not use; the message says why (one line)."""


class ResultStore:
    """The sweep's folder: finished parts, the final table and what is already done.

    Every file it writes carries the sweep's fingerprint and a digest of its rows (key-value
    metadata), so a resume uses only files that provably are this sweep's and intact: `problems`
    names the others before anything runs. The axis columns are not trusted from disk either: the
    point id determines them, so `compact` writes them afresh from the spec's points.
    """

    def __init__(self, out: Path, layout: TableLayout, fingerprint: str):
        self.out = Path(out)
        self.layout = layout
        self.fingerprint = fingerprint
        self._verified: dict[Path, pa.Table] = {}

    @property
    def parts_dir(self) -> Path:
        return self.out / PARTS

    @property
    def results_path(self) -> Path:
        return self.out / RESULTS

    def has_results(self) -> bool:
        return self.results_path.exists() or any(self._part_files())

    def write_part(self, rows: list[dict]) -> Path:
        """One finished chunk, named by a hash of its rows' point ids (a rerun overwrites it)."""
        ids = sorted({row["point_id"] for row in rows})
        name = hashlib.sha256(",".join(ids).encode()).hexdigest()[:16]
        path = self.parts_dir / f"{name}.parquet"
        write_atomic(path, parquet_bytes(self._stamped(self.layout.table(rows))))
        self._verified.pop(path, None)
        return path

    def problems(self) -> list[Problem]:
        """One problem per file on disk that a resume may not use (unreadable, another sweep's,
        altered since written), saying how to recover; the usable ones are kept for the resume."""
        found = []
        if self.parts_dir.exists() and not self.parts_dir.is_dir():
            found.append(Problem(str(self.parts_dir), "", str(self.parts_dir),
                                 "not a folder, yet the sweep keeps its finished chunks there: move it away"))
        for path in self._files():
            try:
                self._read(path)
            except DamagedFile as exc:
                found.append(self._problem(path, exc))
        return found

    def done_points(self) -> set[str]:
        """Point ids that have rows on disk (in the final table or a part)."""
        done: set[str] = set()
        for table in self._tables():
            done.update(table.column("point_id").to_pylist())
        return done

    def compact(self, points: list, compensators: list[str]) -> pa.Table:
        """Merge everything on disk for `points` (the spec's `Point`s, in table order) into
        results.parquet, its rows in that order then in the order of `compensators` (the labels,
        twin included); drop the parts."""
        parts = self._part_files()
        axes = list(self.layout.axes)
        # the axis cells come from the points, not the files: a spec whose values changed type
        # (1.0 and "x" now: a text column) keeps the runs of the points it still has
        tables = [table.drop_columns([name for name in axes if name in table.schema.names])
                  for table in self._tables()]
        if tables:
            merged = pa.concat_tables(tables, promote_options="default")
        else:
            merged = self.layout.table([]).drop_columns(axes)
        by_id = {point.id: point for point in points}
        merged = merged.filter(pc.is_in(merged.column("point_id"), pa.array(sorted(by_id), pa.string())))
        point_rank = {point.id: i for i, point in enumerate(points)}
        label_rank = {label: i for i, label in enumerate(compensators)}
        ids, labels = merged.column("point_id").to_pylist(), merged.column("compensator").to_pylist()
        keys = [(point_rank[pid], label_rank.get(label, len(label_rank)), label)
                for pid, label in zip(ids, labels, strict=True)]
        order = sorted(range(len(keys)), key=keys.__getitem__)  # stable: a repeated row keeps its first
        merged = _unique_rows(merged.take(pa.array(order, pa.int64())))
        values = [dict(by_id[pid].overrides) for pid in merged.column("point_id").to_pylist()]
        for key, kind in self.layout.axes.items():
            merged = merged.append_column(pa.field(key, kind),
                                          pa.array([axis_cell(v[key], kind) for v in values], kind))
        names = self.layout.schema.names
        extra = sorted(set(merged.schema.names) - set(names))
        merged = self._stamped(merged.select([*names, *extra]))
        write_atomic(self.results_path, parquet_bytes(merged))
        for path in parts:
            path.unlink()
        if self.parts_dir.exists() and not any(self.parts_dir.iterdir()):
            self.parts_dir.rmdir()
        return merged

    def _stamped(self, table: pa.Table) -> pa.Table:
        return table.replace_schema_metadata({FINGERPRINT_KEY: self.fingerprint.encode(),
                                              DIGEST_KEY: rows_digest(table).encode()})

    def _read(self, path: Path) -> pa.Table:
        """The file's table if it is readable Parquet, stamped with this sweep's fingerprint, and
        its rows are those written (`DamagedFile` otherwise)."""
        if path in self._verified:
            return self._verified[path]
        try:
            require_regular(path)  # pyarrow would wait on a FIFO for ever, read a folder as a dataset
        except NotRegularFile as error:
            raise DamagedFile(f"{error.kind}, not a regular file") from None
        try:
            table = pq.read_table(path)
            digest = rows_digest(table)  # decodes every name and cell: a flipped byte may break either
        except Exception as exc:  # truncated, bit-flipped, not Parquet, a folder: pyarrow's many errors
            text = str(exc).replace(f"Could not open Parquet input source '{path}': ", "")
            reason = " ".join(text.split()) or type(exc).__name__  # one line
            raise DamagedFile(f"damaged: not a readable Parquet file ({reason})") from None
        metadata = table.schema.metadata or {}
        stamp = metadata.get(FINGERPRINT_KEY)
        if stamp is None:
            raise DamagedFile("carries no sweep fingerprint, so it cannot be shown to belong to this sweep "
                              "(not written by a dawr-mj sweep, or by one before fingerprints were stored)")
        if stamp != self.fingerprint.encode():
            theirs = stamp.decode(errors="replace")
            raise DamagedFile(f"belongs to another sweep (its fingerprint {theirs!r}, this sweep's "
                              f"{self.fingerprint!r}: the base scenario, its 'set' or --set, the "
                              "compensators, the axes or the harness's metrics differ)")
        if metadata.get(DIGEST_KEY) != digest.encode():
            raise DamagedFile("damaged: its rows are not those written (they do not match the digest "
                              "stored with them)")
        self._verified[path] = table
        return table

    @staticmethod
    def _problem(path: Path, damage: DamagedFile) -> Problem:
        """`FILE: what is wrong; how to recover`: deleting it loses only its own points."""
        return Problem(str(path), "", str(path), f"{damage}; delete it and --resume reruns its points (the "
                       "other files are kept), or start a new --out")

    def _part_files(self) -> list[Path]:
        if not self.parts_dir.is_dir():
            return []
        # dot-files are write_atomic's temporaries from an interrupted write: never a result
        return sorted(p for p in self.parts_dir.glob("*.parquet") if not p.name.startswith("."))

    def _files(self) -> list[Path]:
        return ([self.results_path] if self.results_path.exists() else []) + self._part_files()

    def _tables(self):
        for path in self._files():
            try:
                yield self._read(path)
            except DamagedFile as exc:  # `problems` would have refused it: damaged since
                raise ScenarioError([self._problem(path, exc)]) from None


def rows_digest(table: pa.Table) -> str:
    """16 hex digits of SHA-256 over the column names, types and every cell (floats to the last
    digit): what a file held when written, independent of Parquet's encoding and pyarrow's version."""
    columns = [[field.name, str(field.type), table.column(field.name).to_pylist()] for field in table.schema]
    text = json.dumps(columns, separators=(",", ":"), allow_nan=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _unique_rows(table: pa.Table) -> pa.Table:
    """Keep the first row per (point_id, compensator); a resumed chunk may repeat finished ones."""
    ids = table.column("point_id").to_pylist()
    comps = table.column("compensator").to_pylist()
    keep, seen = [], set()
    for i, key in enumerate(zip(ids, comps, strict=True)):
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return table.take(pa.array(keep, pa.int64())) if len(keep) != table.num_rows else table
