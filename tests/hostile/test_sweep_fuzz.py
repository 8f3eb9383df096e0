"""`dawr-mj sweep --resume` on a damaged folder, property-based (hypothesis).

One small sweep runs once; its folder is turned into an interrupted one (half the points in
results.parquet, the others a part each). Every example copies it, damages it at random
(truncated, bit-flipped or replaced files, another sweep's or an unstamped part, a column of
another type, a broken or missing manifest, junk files) and resumes it through `cli.main`, the
function the command runs. It must end in exit 0 with the uninterrupted sweep's table, byte for
byte, or in exit 2 with one line per damaged file, naming only damaged files and changing
nothing on disk; never an exception.
"""

import contextlib
import io
import shutil
import tempfile
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dawr_mj.artifacts import parquet_bytes
from dawr_mj.conventions import TWIN
from dawr_mj.io.run_folder import LOCK_FILE
from dawr_mj.runners import cli
from dawr_mj.runners.sweep.runner import run_sweep
from dawr_mj.runners.sweep.spec import load_sweep, prepare_job
from dawr_mj.runners.sweep.table import PARTS, RESULTS
from tests.conftest import run_cli
from tests.runners.sweep.test_runner import write_spec

SHORT = {"duration": 2.0, "disturbances.0.end": 1.5}
BODY = {"compensators": ["daw", "none"], "set": SHORT,
        "grid": {"plant.friction.coulomb": [20.0, 30.0], "disturbances.0.value": [80.0, 98.0]}}
MANIFEST = "sweep.json"


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """The spec, the uninterrupted table's bytes, an interrupted folder of the same sweep, and
    files to plant in it: another sweep's part and a part without a fingerprint."""
    from dawr_mj.runners.sweep.runner import result_store

    folder = tmp_path_factory.mktemp("fuzz")
    path = write_spec(folder, BODY)
    spec = load_sweep(path)
    reference = run_sweep(spec, out=folder / "reference", workers=2, progress=False)
    rows = reference.table.to_pylist()

    def of(point):
        return [row for row in rows if row["point_id"] == point.id]

    points = spec.points()
    ordered = [points[i] for i in spec.table_order()]
    store = result_store(spec, prepare_job(spec), folder / "base")
    for point in ordered[:2]:  # as a `--limit 2` run leaves them
        store.write_part(of(point))
    store.compact(ordered[:2], ["daw", "none", TWIN])
    parts = [store.write_part(of(point)).name for point in ordered[2:]]  # as a killed resume leaves them
    shutil.copy(reference.out / MANIFEST, store.out / MANIFEST)
    other = load_sweep(write_spec(folder, {**BODY, "set": {**SHORT, "duration": 2.5}}, "other.yaml"))
    foreign = result_store(other, prepare_job(other), folder / "other").write_part(of(ordered[3]))
    return Sweep(spec=path, base=store.out, parts=parts, reference=(reference.out / RESULTS).read_bytes(),
                 foreign=foreign.read_bytes(), unstamped=parquet_bytes(store.layout.table(of(ordered[3]))))


class Sweep:
    """The fixture's sweep (its repr, which hypothesis prints, leaves out the files' bytes)."""

    def __init__(self, *, spec: Path, base: Path, parts: list[str], reference: bytes, foreign: bytes,
                 unstamped: bytes):
        self.spec = spec
        self.base = base
        """The interrupted folder: results.parquet (2 points), parts/ (the other 2, one each), sweep.json."""
        self.parts = parts
        self.reference = reference
        """results.parquet of the uninterrupted sweep."""
        self.foreign = foreign
        """A part of another sweep (another duration), with the same rows."""
        self.unstamped = unstamped
        """A part with this sweep's rows but no fingerprint or digest."""

    def __repr__(self) -> str:
        return f"Sweep({self.base})"


def resume(spec: Path, out: Path) -> tuple[int, str, str]:
    """`dawr-mj sweep SPEC --out OUT --resume` in this process: exit code, stdout, stderr."""
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = cli.main(["sweep", str(spec), "--out", str(out), "--resume", "--workers", "1"])
    return code, stdout.getvalue(), stderr.getvalue()


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file's bytes, but the folder's lock file: the sweep takes the lock before it checks
    the files (so no run slips in between), and the lock holds only the holder's pid."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*")) if p.name != LOCK_FILE}


# ---------------------------------------------------------------------------------------------
# Damage: each kind changes the folder and says which files a resume must (or may) refuse


def _truncate(data: bytes, fraction: float) -> bytes:
    return data[: int(fraction * len(data))]  # always shorter: a Parquet file's footer is at its end


def _flip(data: bytes, flips: list[tuple[float, int]]) -> bytes:
    out = bytearray(data)
    for where, bit in flips:
        if out:
            out[int(where * len(out)) % len(out)] ^= 1 << bit
    return bytes(out)


def _retype(data: bytes, column: str, keep_stamp: bool) -> bytes:
    table = pq.read_table(pa.BufferReader(data))
    index = table.schema.get_field_index(column)
    kind = pa.large_string() if column == "status" else pa.string()  # never the column's type as written
    table = table.set_column(index, pa.field(column, kind), table.column(column).cast(kind))
    return parquet_bytes(table if keep_stamp else table.replace_schema_metadata(None))


REPLACEMENTS = {
    "foreign": lambda s: s.foreign,
    "unstamped": lambda s: s.unstamped,
    "empty": lambda s: b"",
    "text": lambda s: b"point_id,compensator\nabc,daw\n",
    "binary": lambda s: bytes(range(256)) * 4,
    "magic only": lambda s: b"PAR1" + b"\0" * 60 + b"PAR1",
}
MANIFESTS = {
    "empty": b"", "not json": b"{\"fingerprint\": ", "a list": b"[]", "no fingerprint": b"{}",
    "a number": b"{\"fingerprint\": 7}", "binary": b"\xff\xfe\x00garbage",
}
JUNK = {  # name -> (bytes, refused): only a *.parquet file not starting with a dot is a result
    "parts/notes.txt": (b"kept by hand", False),
    "parts/.0123abcd.parquet": (b"half-written", False),  # write_atomic's temporary: never a result
    "README": (b"my sweep", False),
    "parts/zz-junk.parquet": (b"not parquet", True),
}

parquet_targets = st.sampled_from(["results", "part0", "part1"])
damages = st.one_of(
    st.tuples(st.just("truncate"), parquet_targets, st.floats(0.0, 0.999)),
    st.tuples(st.just("flip"), st.sampled_from(["results", "part0", "part1", "manifest"]),
              st.lists(st.tuples(st.floats(0.0, 0.999), st.integers(0, 7)), min_size=1, max_size=3)),
    st.tuples(st.just("replace"), parquet_targets, st.sampled_from(sorted(REPLACEMENTS))),
    st.tuples(st.just("retype"), parquet_targets,
              st.sampled_from(["plant.friction.coulomb", "overshoot", "status"]), st.booleans()),
    st.tuples(st.just("manifest"), st.sampled_from(["delete", *sorted(MANIFESTS)])),
    st.tuples(st.just("junk"), st.sampled_from(sorted(JUNK))),
)


def damage(sweep, folder: Path, steps) -> tuple[set[str], set[str]]:
    """Apply `steps`; return the files a resume must refuse and those it may (a flipped bit can
    land where it changes nothing read), as paths relative to `folder`."""
    names = {"results": RESULTS, "part0": f"{PARTS}/{sweep.parts[0]}", "part1": f"{PARTS}/{sweep.parts[1]}",
             "manifest": MANIFEST}
    must, may = set(), set()
    for kind, *args in steps:
        if kind == "junk":
            name = args[0]
            data, refused = JUNK[name]
            (folder / name).write_bytes(data)
            (must if refused else set()).add(name)
            continue
        if kind == "manifest":
            target = MANIFEST
            if args[0] == "delete":
                (folder / target).unlink(missing_ok=True)
                must.discard(target)
                may.discard(target)
                continue
            (folder / target).write_bytes(MANIFESTS[args[0]])
            must.add(target)
            continue
        target = names[args[0]]
        path = folder / target
        if not path.exists():
            continue  # a manifest deleted earlier in this example
        data = path.read_bytes()
        if kind == "truncate":
            path.write_bytes(_truncate(data, args[1]))
            must.add(target)
        elif kind == "flip":
            path.write_bytes(_flip(data, args[1]))
            may.add(target)
        elif kind == "replace":
            path.write_bytes(REPLACEMENTS[args[1]](sweep))
            must.add(target)
        elif kind == "retype":
            try:
                path.write_bytes(_retype(data, *args[1:]))
            except (pa.ArrowException, KeyError, OSError):  # no longer Parquet with that column
                continue
            must.add(target)
    return must, may - must


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps=st.lists(damages, min_size=1, max_size=3))
def test_a_damaged_folder_resumes_to_the_full_table_or_is_refused_file_by_file(sweep, steps):
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch) / "out"
        shutil.copytree(sweep.base, folder)
        original = snapshot(folder)
        must, may = damage(sweep, folder, steps)
        # a file a damage left as it was (a bit flipped twice) is intact
        before = snapshot(folder)
        must = {name for name in must if before.get(name) != original.get(name)}
        may = {name for name in may if before.get(name) != original.get(name)}
        code, stdout, stderr = resume(sweep.spec, folder)
        if code == 0:
            assert not must, (must, stdout, stderr)
            assert "(4 already done, 0 run" in stdout
            assert (folder / RESULTS).read_bytes() == sweep.reference
            return
        assert code == 2, stderr
        assert snapshot(folder) == before  # nothing written, moved or deleted
        lines = stderr.removeprefix("error: ").splitlines()
        assert stderr.startswith("error: ") and lines, stderr
        reported = set()
        for line in lines:
            path, _, reason = line.partition(": ")
            assert Path(path).parent in (folder, folder / PARTS), line
            assert reason.startswith(("damaged: ", "belongs to another sweep", "carries no sweep fingerprint",
                                      "field 'fingerprint'")), line
            reported.add(str(Path(path).relative_to(folder)))
        assert len(reported) == len(lines)  # one line per file
        assert reported <= must | may, (reported, must, may)
        if reported == {MANIFEST} and "field 'fingerprint'" in stderr:
            return  # a flip made the manifest name another sweep: that one line says it all
        assert must <= reported, (must, reported)
        if reported - {MANIFEST}:
            assert "delete it and --resume reruns its points (the other files are kept)" in stderr


def test_the_undamaged_folder_resumes_to_the_uninterrupted_table(sweep, tmp_path):
    folder = tmp_path / "out"
    shutil.copytree(sweep.base, folder)
    code, stdout, stderr = resume(sweep.spec, folder)
    assert code == 0 and "(4 already done, 0 run" in stdout, stderr
    assert (folder / RESULTS).read_bytes() == sweep.reference and not (folder / PARTS).exists()


@pytest.mark.slow
def test_the_real_command_refuses_a_damaged_folder_with_one_line_per_file(sweep, tmp_path):
    folder = tmp_path / "out"
    shutil.copytree(sweep.base, folder)
    truncated, unstamped = (folder / PARTS / name for name in sweep.parts)
    truncated.write_bytes(truncated.read_bytes()[:100])
    unstamped.write_bytes(sweep.unstamped)
    (folder / MANIFEST).write_text('{"name": "fuzz"', encoding="utf-8")
    expected = {  # another sweep's file: tests/hostile/test_sweep.py
        str(folder / MANIFEST): "damaged: not a sweep manifest (not JSON: ",
        str(truncated): "damaged: not a readable Parquet file (",
        str(unstamped): "carries no sweep fingerprint, so it cannot be shown to belong to this sweep",
    }
    before = snapshot(folder)
    proc = run_cli("sweep", str(sweep.spec), "--out", str(folder), "--resume")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.removeprefix("error: ").splitlines()
    said = dict(line.split(": ", 1) for line in lines)
    assert len(lines) == len(said) == 3 and said.keys() == expected.keys(), proc.stderr
    assert all(said[path].startswith(start) for path, start in expected.items()), proc.stderr
    assert all(said[str(part)].endswith("; delete it and --resume reruns its points (the other files are "
                                        "kept), or start a new --out") for part in (truncated, unstamped))
    assert said[str(folder / MANIFEST)].endswith("; delete it and --resume writes it anew (each results file "
                                                  "carries its own fingerprint)")
    assert snapshot(folder) == before
