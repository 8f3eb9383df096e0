"""`dawr-mj numbers`: the generated blocks of README and the docs, made from runs or checked."""

from __future__ import annotations

from dawr_mj.runners.commands.exits import EXIT_FAILED, EXIT_OK


def numbers(args) -> int:
    from dawr_mj.runners.numbers.blocks import COMMAND, Context, regenerate

    context = Context(runs=args.runs, workers=args.workers)
    stale, written = regenerate(args.files, check=args.check, with_studies=args.with_studies, only=args.only,
                                context=context)
    if args.check:
        for block in stale:
            print(block)
        if stale:
            files = " ".join(str(path) for path in args.files)
            print(f"{len(stale)} block(s) stale; regenerate with `{COMMAND} {files}`")
            return EXIT_FAILED
        print("every block is up to date")
        return EXIT_OK
    for path in written:
        print(f"wrote {path}")
    for block in stale:
        if not block.diff:  # a study block that was not made: its stamp is out of date
            print(block)
    if not written:
        print("every block was up to date: nothing written")
    return EXIT_OK
