"""Every file an ``imuscope`` command will read and write, checked before any work: an output
that is an input, a folder or a device where a file goes, an existing recording kept."""

from __future__ import annotations

import argparse
import os
import sys

from imuscope.app.commands import EXIT_BAD_INPUT


OUTPUT_ARGUMENTS = {
    "process": ("out",),
    "report": ("out",),
    "convert": ("out",),
    "score": ("csv",),
    "spectrum": ("csv",),
    "calibrate": ("out", "keep_log"),
    "record": ("out", "raw"),
    "stream": ("record",),
}
"""Each command's arguments naming a file it writes (``--strides`` and the markers file: see
:func:`command_outputs`)."""
INPUT_ARGUMENTS = (
    "input",
    "inputs",
    "setup",
    "profile",
    "import_csv",
    "import_files",
    "files",
    "map",
    "key_file",
    "send_key_file",
)
RECORDING_ARGUMENTS = {"record": ("out", "raw"), "stream": ("record",), "calibrate": ("keep_log",)}
"""Outputs a device writes into as it goes (no temporary file): an existing file there is kept
unless ``--overwrite`` says otherwise."""


def command_outputs(args: argparse.Namespace) -> list[tuple[str, str]]:
    """(argument, path) of every file the command will write."""
    outputs = [
        (
            f"--{name.replace('_', '-')}"
            if name != "out" or args.command in ("process", "report")
            else "OUT",
            getattr(args, name, None),
        )
        for name in OUTPUT_ARGUMENTS.get(args.command, ())
    ]
    if args.command == "process" and getattr(args, "strides", False) and args.out:
        from imuscope.app.commands.process import strides_name

        outputs.append(("--strides", str(strides_name(args.out))))
    if args.command == "markers" and (args.add or args.note or args.remove or args.import_csv):
        from imuscope.core.logs.markers import sidecar_path

        outputs.append(("the markers file", str(sidecar_path(args.input))))
    return [(what, path) for what, path in outputs if path]


def command_inputs(args: argparse.Namespace) -> list[str]:
    found = []
    for name in INPUT_ARGUMENTS:
        value = getattr(args, name, None)
        found += value if isinstance(value, list) else [value] if value else []
    return found


def check_outputs(args: argparse.Namespace) -> int:
    """0, or exit 2 with the reason printed: an output that is one of the command's inputs (by
    identity), a folder, a block device or a socket where a file is to be written, or an
    existing recording without ``--overwrite``. Checked before any work, so nothing is lost."""
    from imuscope.core.files.outputs import OutputIsInput, output_target, refuse_inputs_as_outputs

    outputs = command_outputs(args)
    inputs = command_inputs(args)
    if args.command in ("process", "report") and args.input and os.path.isdir(args.input):
        outputs = [
            (what, path) for what, path in outputs if what != "--out"
        ]  # a folder of results: checked per log
    try:
        refuse_inputs_as_outputs(outputs, inputs)
        for what, path in outputs:
            output_target(path)
    except (OutputIsInput, OSError) as exc:
        print(f"imuscope {args.command}: {os_error_text(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not getattr(args, "overwrite", False):
        for name in RECORDING_ARGUMENTS.get(args.command, ()):
            path = getattr(args, name, None)
            if path and os.path.isfile(path):
                print(
                    f"imuscope {args.command}: {path}: exists; it is kept (give --overwrite to replace it, "
                    "or name another file)",
                    file=sys.stderr,
                )
                return EXIT_BAD_INPUT
    return 0


def os_error_text(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)
