"""Where robot descriptions come from: the URDFs shipped in `models/` and those named by the scenario."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dawr_mj.errors import Problem, ScenarioError

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


@dataclass(frozen=True)
class RobotEntry:
    """A robot the harness can load by name."""

    name: str
    urdf: Path
    description: str


def shipped_robots() -> dict[str, RobotEntry]:
    """Robots whose URDF lives in `models/NAME/NAME.urdf`."""
    robots = {}
    for folder in sorted(p for p in MODELS_DIR.iterdir() if p.is_dir()) if MODELS_DIR.is_dir() else []:
        urdf = folder / f"{folder.name}.urdf"
        if urdf.is_file():
            robots[folder.name] = RobotEntry(folder.name, urdf, _first_comment(urdf))
    return robots


def resolve_urdf(*, name: str | None, urdf: str | None, base_dir: Path, file: str) -> Path:
    """The URDF file for a scenario's `robot` block, or a ScenarioError naming the field."""
    if urdf is not None:
        path = Path(urdf)
        if not path.is_absolute():
            path = (base_dir / path).resolve()
        if not path.is_file():
            raise ScenarioError([Problem(file, "robot.urdf", urdf, f"an existing URDF file (looked for {path})")])
        return path
    robots = shipped_robots()
    if name not in robots:
        raise ScenarioError(
            [Problem(file, "robot.name", name, f"one of the known robots: {', '.join(sorted(robots))}")]
        )
    return robots[name].urdf


def _first_comment(urdf: Path) -> str:
    text = urdf.read_text(encoding="utf-8", errors="replace")
    start = text.find("<!--")
    if start < 0:
        return ""
    end = text.find("-->", start)
    return " ".join(text[start + 4 : end].split())
