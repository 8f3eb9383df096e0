"""How the dawr-mj process starts (`lifetime.prepare_process`) and ends (`lifetime.exit_skipping_teardown`:
the exit handlers run, the output is flushed, the interpreter's teardown is skipped). In real
subprocesses."""

import os
import subprocess
import sys
import textwrap

CHILD = textwrap.dedent("""
    import atexit, os, sys
    from dawr_mj.runners.lifetime import exit_skipping_teardown

    class Teardown:
        # runs when the interpreter frees the module's globals; what it uses is bound beforehand,
        # since modules are being emptied by then
        def __del__(self, write=os.write, fd=os.open(sys.argv[1], os.O_WRONLY | os.O_CREAT)):
            write(fd, b"torn down")

    kept = Teardown()
    atexit.register(lambda: print("exit handler ran"))
    print("\\n".join(f"line {i}" for i in range(20000)))  # more than a pipe's buffer
    print("to stderr", file=sys.stderr)
    END
""")


def _child(tmp_path, end: str) -> tuple[subprocess.CompletedProcess, bool]:
    marker = tmp_path / "teardown"
    proc = subprocess.run([sys.executable, "-c", CHILD.replace("END", end), str(marker)],
                          capture_output=True, text=True, timeout=120)
    return proc, marker.read_bytes() == b"torn down"


def test_the_exit_keeps_the_status_the_handlers_and_the_output(tmp_path):
    proc, torn_down = _child(tmp_path, "exit_skipping_teardown(7)")
    lines = proc.stdout.splitlines()
    assert proc.returncode == 7
    assert lines[:20000] == [f"line {i}" for i in range(20000)]
    assert lines[20000:] == ["exit handler ran"]
    assert proc.stderr == "to stderr\n"
    assert not torn_down  # the teardown is what it skips


def test_a_plain_exit_tears_down(tmp_path):
    """The check above can fail: the same child ending with sys.exit frees its globals."""
    proc, torn_down = _child(tmp_path, "sys.exit(7)")
    assert proc.returncode == 7 and proc.stdout.endswith("exit handler ran\n")
    assert torn_down


def test_python_m_dawr_mj_ends_with_the_commands_status(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "dawr_mj", "--help"], capture_output=True, text=True,
                        timeout=120)
    assert ok.returncode == 0 and ok.stdout.startswith("usage: dawr-mj ")
    bad = subprocess.run([sys.executable, "-m", "dawr_mj", "run", str(tmp_path / "none.yaml")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "none.yaml" in bad.stderr


PROBE = ("from dawr_mj.runners.lifetime import prepare_process; prepare_process(); import mujoco, os, sys; "
         "print(os.environ['MUJOCO_GL'], 'mujoco.glfw' in sys.modules)")


def _probe(env: dict) -> str:
    full = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | env
    return subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=full,
                          timeout=120, check=True).stdout.strip()


def test_the_command_loads_no_opengl_backend_unless_asked():
    """`dawr-mj` renders nothing with MuJoCo: GLFW is not loaded, unless the user's MUJOCO_GL asks."""
    assert _probe({}) == "disable False"
    assert _probe({"MUJOCO_GL": "glfw"}) == "glfw True"
