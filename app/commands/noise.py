"""``imuscope noise IN [--start-s S] [--stop-s S] [--json]``: the sensors' noise from a still log.

Allan deviation (``imuscope.core.analysis.allan``) of the gyroscope and the accelerometer, and the figures data
sheets quote: angle / velocity random walk, bias instability and, on a long enough log, rate
random walk. Exit 0 with the figures; 2 unreadable input; 3 when the log cannot give them: too
short, or the board moves (motion is not noise).
"""

from __future__ import annotations

from imuscope.app.commands import EXIT_NOT_GOOD_ENOUGH, EXIT_OK, analyse_stretch, print_json_verdict


def run(args) -> int:
    from imuscope.core.analysis.allan import figure_lines, report_json, still_allan_report

    report = analyse_stretch(args, still_allan_report)
    reason = report["reason"]
    if args.json:
        return print_json_verdict(report_json(report), reason, args)
    else:
        print(
            f"noise: {'REFUSED' if reason else 'ACCEPTED'} ({report['duration_s']:.1f} s, {report['samples']} "
            f"samples at {1e3 * report['sample_interval_s']:.3g} ms, still {100 * report['still_fraction']:.0f} %)"
        )
        print(
            f"  reason: {reason}"
            if reason
            else "\n".join("  " + line for line in figure_lines(report))
        )
    return EXIT_OK if reason is None else EXIT_NOT_GOOD_ENOUGH
