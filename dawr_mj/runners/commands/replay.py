"""`dawr-mj replay`: a recording in the rerun viewer, its web viewer, or a headless screenshot.

Every argument, then the path, is checked before rerun is imported (seconds on a loaded machine).
Ctrl-C and SIGTERM stop the viewer and end with one line, as a sweep does (exit 130, 143)."""

from __future__ import annotations

import math
import sys

from dawr_mj.runners.commands.exits import EXIT_BAD_INPUT, stopped, terminate_as_interrupt


def replay(args) -> int:
    if args.web and (args.screenshot is not None or args.out is not None):
        print("error: replay: --web serves the viewer, --screenshot T --out FILE.png renders it: give one",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.port is not None and not args.web:
        print(f"error: replay: --port {args.port} is the web viewer's port: give it with --web",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if (args.screenshot is None) != (args.out is None):
        print("error: replay: --screenshot T and --out FILE.png go together", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out is not None and (args.out.suffix.lower() != ".png" or not math.isfinite(args.screenshot)):
        print(f"error: replay: --out {args.out} --screenshot {args.screenshot}: a .png file and a finite "
              f"time [s]", file=sys.stderr)
        return EXIT_BAD_INPUT
    from dawr_mj.io.rrd_file import resolve_recording

    resolve_recording(args.path)  # a wrong path is said at once, before the imports below
    viewer = "the web viewer" if args.web else "the headless viewer" if args.out is not None else "the viewer"
    try:
        with terminate_as_interrupt():
            return _open(args)
    except KeyboardInterrupt as stop:  # the viewer is stopped by now
        what, code = stopped(stop)
        print(f"{what}: {viewer} is stopped", file=sys.stderr)
        return code


def _open(args) -> int:
    if args.web:
        from dawr_mj.runners.replay import serve_web

        serve_web(args.path, args.port)  # serves until stopped, or raises why it cannot
    if args.out is None:
        from dawr_mj.runners.replay import replay as open_viewer

        return open_viewer(args.path)
    from dawr_mj.runners.screenshot import screenshot

    print(f"wrote {screenshot(args.path, args.screenshot, args.out)}")
    return 0
