"""One module per CLI command, each with ``run(args) -> exit status``; imported only when used."""


def analyse_stretch(args, analyse):
    """``analyse(block)`` of the samples of ``args.input`` from ``--start-s`` to ``--stop-s``; a
    stretch it refuses (ValueError: too short, a gap) becomes an ImuscopeError naming the file."""
    from core.errors import ImuscopeError
    from core.logs import open_log

    block = open_log(args.input).read_all().slice_time(args.start_s, args.stop_s)
    try:
        return analyse(block)
    except ValueError as exc:
        raise ImuscopeError(f"{args.input}: {exc}") from exc
