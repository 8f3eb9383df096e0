"""The viewer's copy of a URDF: a mesh that cannot be lightened is said once per cache, not per run."""

import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

URDF = """<?xml version="1.0"?>
<robot name="one_link">
  <link name="base"><visual><geometry><mesh filename="nothing.stl"/></geometry></visual></link>
</robot>
"""
COPY = ("import sys; from pathlib import Path\n"
        "from dawr_mj.io.recording.viewer_urdf import viewer_urdf\n"
        "with viewer_urdf(Path(sys.argv[1]), None): pass\n")


def _copy_in_a_fresh_process(urdf, cache) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "DAWR_MJ_CACHE": str(cache)}
    proc = subprocess.run([sys.executable, "-c", COPY, str(urdf)], env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stderr


@pytest.mark.slow
def test_a_mesh_that_cannot_be_lightened_is_warned_about_once_per_cache(tmp_path):
    (tmp_path / "nothing.stl").write_bytes(b"solid nothing\nendsolid nothing\n")  # no triangles
    urdf = tmp_path / "one_link.urdf"
    urdf.write_text(URDF, encoding="utf-8")
    first = _copy_in_a_fresh_process(urdf, tmp_path / "cache")
    (line,) = first.splitlines()
    assert line.startswith(f"warning: {urdf}: link 'base': mesh {tmp_path / 'nothing.stl'} goes into the "
                           "recording as it is, not as a light copy (")
    kept = next((tmp_path / "cache" / "viewer_meshes").glob("*.failed"))
    assert line.endswith(f"; said once ({kept} keeps it)")
    assert _copy_in_a_fresh_process(urdf, tmp_path / "cache") == ""  # the next run: nothing to say
    assert _copy_in_a_fresh_process(urdf, tmp_path / "other") == first.replace(
        str(tmp_path / "cache"), str(tmp_path / "other"))  # another cache has not heard it
