"""The lock: uv.lock records pyproject.toml's requirements as they are, the files pip installs
from are what uv.lock exports, and `locked_versions` tells which installed packages differ."""

import importlib.metadata
import subprocess
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from uv import find_uv_bin

from dawr_mj.io.locked_versions import LOCKED_FILE, describe, lock_status, locked_here

ROOT = Path(__file__).resolve().parents[2]

# (file, the arguments of `uv export` that make it): requirements/update's commands
EXPORTS = [
    ("requirements/run.txt", ["--group", "build"]),
    ("requirements/test.txt", ["--group", "build", "--extra", "test"]),
    ("dawr_mj/locked.txt", ["--no-hashes", "--no-annotate"]),
]


def _export(args: list[str]) -> str:
    """What `uv export` writes from uv.lock, offline (it reads the lock, it resolves nothing),
    without the header (which repeats the command line)."""
    command = [find_uv_bin(), "export", "--quiet", "--frozen", "--offline", "--no-emit-project",
               "--no-header", *args]
    return subprocess.run(command, cwd=ROOT, check=True, capture_output=True, text=True).stdout


def _without_header(text: str) -> str:
    lines = text.splitlines(keepends=True)
    while lines and lines[0].startswith("#"):
        lines.pop(0)
    return "".join(lines)


@pytest.mark.parametrize(("path", "args"), EXPORTS, ids=[path for path, _ in EXPORTS])
def test_each_install_file_is_what_the_lock_exports(path, args):
    committed = _without_header((ROOT / path).read_text(encoding="utf-8"))
    assert _export(args) == committed, f"{path} is stale: run requirements/update"


def _requirements(items) -> set[str]:
    return {str(Requirement(item)) for item in items}


def test_the_lock_was_made_from_pyprojects_requirements_as_they_are_now():
    """What `uv lock --check` checks first, without the network: the project's requirements that
    uv.lock recorded are pyproject.toml's (a changed range needs requirements/update)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    lock = tomllib.loads((ROOT / "uv.lock").read_text(encoding="utf-8"))
    ours = next(p for p in lock["package"] if p["name"] == canonicalize_name(project["project"]["name"]))
    recorded = set()
    for item in ours["metadata"]["requires-dist"]:
        text = item["name"] + (f"[{','.join(item['extras'])}]" if "extras" in item else "")
        text += item.get("specifier", "") + (f"; {item['marker']}" if "marker" in item else "")
        recorded.add(str(Requirement(text)))
    wanted = _requirements(project["project"]["dependencies"])
    for extra, items in project["project"]["optional-dependencies"].items():
        wanted |= {str(Requirement(f"{item}; extra == '{extra}'")) for item in items}
    assert recorded == wanted
    groups = {name: {str(Requirement(i["name"] + i.get("specifier", ""))) for i in items}
              for name, items in ours["metadata"]["requires-dev"].items()}
    assert groups == {name: _requirements(items) for name, items in project["dependency-groups"].items()}


def test_every_locked_version_is_in_its_range_and_every_install_line_is_hashed():
    lock = tomllib.loads((ROOT / "uv.lock").read_text(encoding="utf-8"))
    versions: dict[str, set[str]] = {}
    for package in lock["package"]:
        versions.setdefault(package["name"], set()).add(package["version"])
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    for text in project["project"]["dependencies"]:
        requirement = Requirement(text)
        locked = versions[canonicalize_name(requirement.name)]
        assert all(requirement.specifier.contains(v) for v in locked), (text, locked)
    for path in ("requirements/run.txt", "requirements/test.txt"):
        lines = (ROOT / path).read_text(encoding="utf-8").splitlines()
        pins = [k for k, line in enumerate(lines) if "==" in line and not line.startswith(("#", " "))]
        assert pins and all(lines[k + 1].strip().startswith("--hash=sha256:") for k in pins), path


def test_the_packaged_lock_names_the_runtime_packages_for_this_python():
    locked = locked_here(LOCKED_FILE.read_text(encoding="utf-8"))
    for name in ("mujoco", "pin", "numpy", "rerun-sdk", "pydantic", "example-robot-data"):
        assert name in locked
    assert "pytest" not in locked and "setuptools" not in locked  # test and build tools are not


def test_lock_status_names_each_package_that_differs_and_skips_other_pythons(tmp_path):
    numpy, mujoco = importlib.metadata.version("numpy"), importlib.metadata.version("mujoco")
    locked = tmp_path / "locked.txt"
    locked.write_text(
        f"numpy=={numpy} ; python_full_version >= '3.0'\n"
        "mujoco==0.0.1\n"
        "no-such-distribution-here==1.0\n"
        "pin==0.0.1 ; python_full_version < '3.0'\n",  # another Python's line: not this one's
        encoding="utf-8",
    )
    status = lock_status(locked)
    assert status.locked == {"numpy": numpy, "mujoco": "0.0.1", "no-such-distribution-here": "1.0"}
    assert not status.matches
    assert {d.name: (d.installed, d.locked) for d in status.differs} == {
        "mujoco": (mujoco, "0.0.1"), "no-such-distribution-here": (None, "1.0")}
    assert status.summary() == (f"not the locked versions: mujoco {mujoco} (locked 0.0.1), "
                                "no-such-distribution-here not installed (locked 1.0)")
    locked.write_text(f"numpy=={numpy}\n# a comment\n\n", encoding="utf-8")
    one = lock_status(locked)
    assert one.matches and one.summary() == "the locked versions (all 1 packages)"
    locked.write_text("pin==0.0.1 ; sys_platform == 'no-such-platform'\n", encoding="utf-8")
    assert describe(lock_status(locked).as_json()).startswith("no locked versions for this Python")
