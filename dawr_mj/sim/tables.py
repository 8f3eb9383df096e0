"""A run's traces as tables: the wide form written to `traces.parquet`, the long form for plotting.

Wide (`traces_table`): one row per (row label, sample). Columns: `row` (string: the compensator's
label, or "unsaturated" for the twin), `time` [s], then one float64 column per signal and output
or joint, named `SIGNAL.NAME`, signal-major:

    per output NAME:  y.NAME  dy.NAME  y_d.NAME  e.NAME  x_c.NAME  x_aw_pos.NAME  x_aw_vel.NAME
    per joint JOINT:  q.JOINT  qd.JOINT  u.JOINT  sat_u.JOINT  d.JOINT
    once:             f_wall
    with imperfect sensing (`Trace.measured`): q_measured.JOINT  qd_measured.JOINT  f_wall_measured

Units, for an output in U ("m", "rad" or "N") and a joint in "rad" or "m": y, y_d, e and
x_aw_pos [U]; dy and x_aw_vel [U/s]; x_c [U s]; q [rad or m]; qd [rad/s or m/s]; u, sat_u and d
[N m or N]; f_wall [N] (0 without a wall). Each field's metadata holds its unit (`unit`); the
schema's metadata holds `scenario` (the name), `units` (JSON: column -> unit) and `rows` (JSON:
per row its label, whether it was saturated, its status and, if it ended early, when and why:
`Trace.ending_fields`). Rows follow the run's row order (the compensators as listed, the twin
last), then time; a diverged (or failed) row holds only the samples it recorded.

Long (`traces_long`): columns `time` [s], `row`, `output` (the output's or the joint's name; ""
for f_wall and f_wall_measured), `signal` (the column's SIGNAL: "y", "q", "f_wall", ...) and
`value` (in the wide column's unit); row, output and signal are dictionary-encoded (categoricals
in pandas). Ordered by row, then by the wide form's column order, then time: a trace of n samples
has n x (signals) rows.

Both depend on the run alone, so the same scenario gives the same Parquet bytes
(`traces_parquet`). pandas is optional: `long_frame` (`ScenarioOutcome.to_pandas`) imports it when called.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from dawr_mj.artifacts import parquet_bytes
from dawr_mj.conventions import TWIN, effort_unit
from dawr_mj.sim.trace import RunResult, Trace

TRACES_FILE = "traces.parquet"
PANDAS_HINT = "pip install 'dawr_mj[pandas]'"


@dataclass(frozen=True)
class Column:
    """One float64 column of the wide form: its signal, the output or joint it is of ("" for none),
    its unit and how to read it from a trace ((n,) array)."""

    signal: str
    name: str
    unit: str
    read: Callable[[Trace], np.ndarray]

    @property
    def title(self) -> str:
        """The column's name: `SIGNAL.NAME`, or `SIGNAL` alone when it is of no output or joint."""
        return f"{self.signal}.{self.name}" if self.name else self.signal


def _per(unit: str, suffix: str) -> str:
    return f"{unit}{suffix}" if unit else ""


def _units(names: list[str], units: list[str]) -> list[str]:
    return list(units) if len(units) == len(names) else [""] * len(names)


def columns(result: RunResult) -> list[Column]:
    """The wide form's float64 columns for this run, in order (see the module's docstring)."""
    first = result.twin
    outputs, out_units = list(first.output_names), _units(first.output_names, first.output_units)
    joints, joint_units = list(first.joint_names), _units(first.joint_names, first.joint_units)
    rows = [*result.traces.values(), result.twin]
    cols: list[Column] = []
    per_output = (
        ("y", "", lambda tr, j: tr.y[:, j]),
        ("dy", "/s", lambda tr, j: tr.dy[:, j]),
        ("y_d", "", lambda tr, j: tr.y_d[:, j]),
        ("e", "", lambda tr, j: tr.y[:, j] - tr.y_d[:, j]),
        ("x_c", " s", lambda tr, j: tr.x_c[:, j]),
        ("x_aw_pos", "", lambda tr, j: tr.x_aw[:, 0, j]),
        ("x_aw_vel", "/s", lambda tr, j: tr.x_aw[:, 1, j]),
    )
    for signal, suffix, read in per_output:
        for j, (name, unit) in enumerate(zip(outputs, out_units, strict=True)):
            cols.append(Column(signal, name, _per(unit, suffix), lambda tr, j=j, read=read: read(tr, j)))

    def joint_signal(signal: str, unit_of: Callable[[str], str], read) -> None:
        for j, (name, unit) in enumerate(zip(joints, joint_units, strict=True)):
            cols.append(Column(signal, name, unit_of(unit), lambda tr, j=j: read(tr)[:, j]))

    def same(unit: str) -> str:
        return unit

    def speed(unit: str) -> str:
        return _per(unit, "/s")

    joint_signal("q", same, lambda tr: tr.q)
    joint_signal("qd", speed, lambda tr: tr.qd)
    joint_signal("u", effort_unit, lambda tr: tr.u)
    joint_signal("sat_u", effort_unit, lambda tr: tr.sat_u)
    joint_signal("d", effort_unit, lambda tr: tr.d)
    cols.append(Column("f_wall", "", "N", lambda tr: tr.f_wall))
    if any(tr.measured is not None for tr in rows):
        joint_signal("q_measured", same, lambda tr: _measured(tr, 0))
        joint_signal("qd_measured", speed, lambda tr: _measured(tr, 1))
        cols.append(Column("f_wall_measured", "", "N", lambda tr: _measured(tr, 2)))
    return cols


def _measured(trace: Trace, which: int) -> np.ndarray:
    """The sensed q, qd or wall force; NaN for a row that measured exactly (no row of one run
    does: sensing is the scenario's, the same for every row)."""
    if trace.measured is None:
        shape = trace.f_wall.shape if which == 2 else trace.q.shape
        return np.full(shape, np.nan)
    return trace.measured[which]


def _labelled(result: RunResult) -> list[tuple[str, Trace]]:
    return [*result.traces.items(), (TWIN, result.twin)]


def _metadata(result: RunResult, cols: list[Column]) -> dict[bytes, bytes]:
    units = {"time": "s", **{c.title: c.unit for c in cols}}
    rows = [
        {"row": label, "saturated": trace.saturated, "status": trace.status, "samples": len(trace.t),
         **trace.ending_fields()}
        for label, trace in _labelled(result)
    ]
    return {
        b"scenario": str(getattr(result.scenario, "name", "")).encode(),
        b"units": json.dumps(units).encode(),
        b"rows": json.dumps(rows).encode(),
    }


def traces_table(result: RunResult) -> pa.Table:
    """The wide form of every row's trace (the module's docstring lists the columns and units):
    what `traces.parquet` holds. Shape: (sum of the rows' samples) x (2 + signals)."""
    cols = columns(result)
    labelled = _labelled(result)
    labels = [label for label, trace in labelled for _ in range(len(trace.t))]
    fields = [pa.field("row", pa.string(), nullable=False),
              pa.field("time", pa.float64(), nullable=False, metadata={"unit": "s"})]
    arrays = [_strings(labels), _floats(np.concatenate([trace.t for _, trace in labelled]))]
    for col in cols:
        fields.append(pa.field(col.title, pa.float64(), metadata={"unit": col.unit}))
        arrays.append(_floats(np.concatenate([np.asarray(col.read(trace), dtype=np.float64)
                                              for _, trace in labelled])))
    schema = pa.schema(fields, metadata=_metadata(result, cols))
    return pa.Table.from_arrays(arrays, schema=schema)


# A run's table is built from Arrow buffers, not with `pa.array`: `pa.array` imports pandas (about
# 0.3 s) to ask whether its input is a pandas object, and a plain run uses no pandas.
def _floats(values: np.ndarray) -> pa.Array:
    """float64 `values` as an Arrow array (no nulls: a NaN stays a NaN, as `pa.array` keeps it)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), len(values), [None, pa.py_buffer(values)])


def _strings(texts: list[str]) -> pa.Array:
    """`texts` as an Arrow string array (no nulls)."""
    encoded = [text.encode() for text in texts]
    offsets = np.zeros(len(encoded) + 1, dtype=np.int32)
    np.cumsum([len(b) for b in encoded], out=offsets[1:])
    return pa.Array.from_buffers(pa.string(), len(encoded), [None, pa.py_buffer(offsets),
                                                             pa.py_buffer(b"".join(encoded))])


def traces_long(result: RunResult) -> pa.Table:
    """The long form (module docstring): columns time [s], row, output, signal, value; a trace of
    n samples gives n x len(signals) rows, ordered by row, then signal column, then time."""
    cols = columns(result)
    labelled = _labelled(result)
    k = len(cols)
    outputs = list(dict.fromkeys(c.name for c in cols))
    signals = list(dict.fromkeys(c.signal for c in cols))
    output_of = np.array([outputs.index(c.name) for c in cols], dtype=np.int32)
    signal_of = np.array([signals.index(c.signal) for c in cols], dtype=np.int32)
    times, rows, outs, sigs, values = [], [], [], [], []
    for r, (_, trace) in enumerate(labelled):
        n = len(trace.t)
        block = np.empty((k, n))
        for i, col in enumerate(cols):
            block[i] = col.read(trace)
        times.append(np.tile(trace.t, k))
        rows.append(np.full(n * k, r, dtype=np.int32))
        outs.append(np.repeat(output_of, n))
        sigs.append(np.repeat(signal_of, n))
        values.append(block.ravel())

    def coded(indices: list[np.ndarray], names: list[str]) -> pa.DictionaryArray:
        return pa.DictionaryArray.from_arrays(pa.array(np.concatenate(indices), pa.int32()),
                                              pa.array(names, pa.string()))

    schema = pa.schema(
        [pa.field("time", pa.float64(), nullable=False, metadata={"unit": "s"}),
         pa.field("row", pa.dictionary(pa.int32(), pa.string()), nullable=False),
         pa.field("output", pa.dictionary(pa.int32(), pa.string()), nullable=False),
         pa.field("signal", pa.dictionary(pa.int32(), pa.string()), nullable=False),
         pa.field("value", pa.float64())],
        metadata=_metadata(result, cols),
    )
    arrays = [pa.array(np.concatenate(times), pa.float64()),
              coded(rows, [label for label, _ in labelled]), coded(outs, outputs), coded(sigs, signals),
              pa.array(np.concatenate(values), pa.float64())]
    return pa.Table.from_arrays(arrays, schema=schema)


def traces_parquet(result: RunResult) -> bytes:
    """`traces_table(result)` as one zstd-compressed Parquet file (`artifacts.parquet_bytes`), the
    floats byte-stream-split and only `row` dictionary-encoded (6.5 MB instead of 10 MB for
    panda_push): the same run gives the same bytes."""
    return parquet_bytes(traces_table(result), dictionary=["row"], byte_stream_split=True)


def require_pandas():
    """pandas, imported now; an ImportError saying how to install it when it is missing."""
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(f"this needs pandas, an optional dependency of dawr_mj: {PANDAS_HINT}") from exc
    return pandas


def long_frame(result: RunResult):
    """`traces_long(result)` as a pandas DataFrame: row, output and signal are categoricals."""
    require_pandas()
    return traces_long(result).to_pandas()
