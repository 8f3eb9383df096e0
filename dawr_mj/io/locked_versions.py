"""Whether this Python runs the versions the project's lock pins, and which packages differ.

The repository's lock (`uv.lock`, exported to `requirements/run.txt` and `requirements/test.txt`
for pip) is made by `requirements/update`, which also writes `LOCKED_FILE` into the package: the
runtime packages only, one `name==version ; marker` line each (a package may have one line per
Python range, e.g. numpy). It ships in the wheel, so an installed dawr_mj can tell, without the
repository, whether the numbers it makes were made with the locked versions: `run_info.json` and
`report.html` say so (`lock_status`).
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

from packaging.markers import Marker
from packaging.utils import canonicalize_name
from packaging.version import InvalidVersion, Version

LOCKED_FILE = Path(__file__).resolve().parents[1] / "locked.txt"
"""The runtime packages of the lock, as `uv export --no-hashes` writes them."""


@dataclass(frozen=True)
class VersionDifference:
    """A locked package this Python has at another version (`installed` None: not installed)."""

    name: str
    locked: str
    installed: str | None


@dataclass(frozen=True)
class LockStatus:
    """How the installed packages compare with the lock, for this Python and platform.

    `locked`: {name: version} the lock pins here (empty where the lock does not cover the
    platform, e.g. not Linux x86-64); `differs`: the packages installed at another version, by
    name. `matches` is True when every locked package is installed at its locked version.
    """

    locked: dict[str, str]
    differs: tuple[VersionDifference, ...]

    @property
    def matches(self) -> bool:
        return bool(self.locked) and not self.differs

    def summary(self) -> str:
        """One line: 'the locked versions (all N packages)', or which packages differ and how."""
        return describe(self.as_json())

    def as_json(self) -> dict:
        """The `lock` entry of run_info.json."""
        return {
            "matches": self.matches,
            "packages": len(self.locked),
            "differs": {d.name: {"installed": d.installed, "locked": d.locked} for d in self.differs},
        }


def describe(lock: dict) -> str:
    """run_info.json's `lock` entry (`LockStatus.as_json`) in words, for the report."""
    if not lock.get("packages"):
        return "no locked versions for this Python and platform (the lock covers Linux x86-64)"
    if lock.get("matches"):
        return f"the locked versions (all {lock['packages']} packages)"
    differs = ", ".join(f"{name} {v['installed'] or 'not installed'} (locked {v['locked']})"
                        for name, v in lock.get("differs", {}).items())
    return f"not the locked versions: {differs}"


def locked_here(text: str) -> dict[str, str]:
    """{canonical name: version} of the `name==version ; marker` lines of `text` whose marker holds
    for this Python (comments, blank lines and options skipped)."""
    pins = {}
    for line in text.splitlines():
        requirement = line.split("#", 1)[0].strip()
        if not requirement or requirement.startswith("-"):
            continue
        pin, _, marker = requirement.partition(";")
        name, _, version = pin.partition("==")
        if marker.strip() and not Marker(marker.strip()).evaluate():
            continue
        pins[canonicalize_name(name.strip())] = version.strip()
    return pins


def lock_status(locked_file: Path = LOCKED_FILE) -> LockStatus:
    """The installed versions of the locked runtime packages against their locked versions."""
    locked = locked_here(Path(locked_file).read_text(encoding="utf-8"))
    differs = []
    for name, version in sorted(locked.items()):
        try:
            installed = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            installed = None
        if not _same(installed, version):
            differs.append(VersionDifference(name, version, installed))
    return LockStatus(locked, tuple(differs))


def _same(installed: str | None, locked: str) -> bool:
    """Equal as versions ("6.0" is "6.0.0"), or as strings where one is not a version."""
    if installed is None:
        return False
    try:
        return Version(installed) == Version(locked)
    except InvalidVersion:
        return installed == locked
