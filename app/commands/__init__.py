"""One module per CLI command, each with ``run(args) -> exit status``; imported only when used."""


def analyse_stretch(args, analyse):
    """``analyse(block)`` of the samples of ``args.input`` from ``--start-s`` to ``--stop-s``; a
    stretch it refuses (ValueError: too short, a gap) becomes an ImuscopeError naming the file."""
    from imuscope.core.errors import ImuscopeError
    from imuscope.core.logs import open_log

    block = open_log(args.input).read_all().slice_time(args.start_s, args.stop_s)
    try:
        return analyse(block)
    except ValueError as exc:
        raise ImuscopeError(f"{args.input}: {exc}") from exc


# interfaces.md: 2 = bad usage or unreadable input, 3 = valid input, but the job cannot be done well
EXIT_OK, EXIT_BAD_INPUT, EXIT_NOT_GOOD_ENOUGH = 0, 2, 3


def print_json_verdict(out: dict, reason: str | None, args) -> int:
    """``out`` as one JSON object on stdout with interfaces.md's verdict (``accepted``,
    ``reason``) and the source file; returns the exit status that goes with it."""
    import json
    import sys

    out.update(accepted=reason is None, reason=reason, source_file=str(args.input))
    json.dump(out, sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return EXIT_OK if reason is None else EXIT_NOT_GOOD_ENOUGH
