"""The live plots, described as data: one row per plot (title, unit, channels, colours).

Each channel names a column of the *display frame* (see :mod:`imuscope.core.session.display_frame`): a dict of
name → (N,) arrays computed once per frame from a sample block and its results. Adding a plot is
adding a row here; the plot panel draws whatever this table says.
"""

from __future__ import annotations

from dataclasses import dataclass

from imuscope.core.session.display_frame import DETECTOR_CLIP

# Colour-blind-friendly x/y/z (+ a fourth and a norm), consistent across every plot and the 3D view.
X_COLOUR = "#e8514a"
Y_COLOUR = "#5cb85c"
Z_COLOUR = "#4a90e2"
W_COLOUR = "#c0c0c0"
NORM_COLOUR = "#f0ad4e"


@dataclass(frozen=True)
class Channel:
    label: str  # legend text
    column: str  # display-frame column
    colour: str
    dashed: bool = False
    statistics: bool = True  # listed in a time range's statistics (not a constant reference line)


@dataclass(frozen=True)
class PlotSpec:
    key: str
    title: str
    unit: str
    channels: tuple[Channel, ...]
    lanes: bool = False  # flag lanes: each channel is a 0/1 signal drawn in its own band
    ceiling: float | None = (
        None  # the display frame clips values here; the readout says "≥ ceiling"
    )
    needs_truth: bool = (
        False  # shown only for a log with a ground truth (a simulator recording, BROAD)
    )
    short: str = ""  # a name for narrow places (the range table); the title when empty

    @property
    def short_title(self) -> str:
        return self.short or self.title


def _xyz(prefix: str, dashed: bool = False, labels=("x", "y", "z")) -> tuple[Channel, ...]:
    colours = (X_COLOUR, Y_COLOUR, Z_COLOUR)
    return tuple(
        Channel(f"{label}", f"{prefix}_{axis}", colour, dashed)
        for label, axis, colour in zip(labels, "xyz", colours)
    )


PLOTS: tuple[PlotSpec, ...] = (
    # each sensor with its magnitude: |a| is 1 g at rest, |ω| what the stationary detector reads
    PlotSpec(
        "acc", "Accelerometer", "g", _xyz("acc_g") + (Channel("|a|", "acc_norm_g", NORM_COLOUR),)
    ),
    PlotSpec(
        "gyro",
        "Gyroscope",
        "°/s",
        _xyz("gyro_dps") + (Channel("|ω|", "gyro_norm_dps", NORM_COLOUR),),
    ),
    PlotSpec(
        "mag",
        "Compass (raw dashed, corrected solid)",
        "G",
        _xyz("mag_raw_gauss", dashed=True, labels=("x raw", "y raw", "z raw"))
        + _xyz("mag_gauss")
        + (Channel("|B|", "mag_norm_gauss", NORM_COLOUR),),
        short="Compass",
    ),
    PlotSpec(
        "euler",
        "Attitude (Euler ZYX)",
        "°",  # dashed: the compare choice (see below)
        (
            Channel("roll", "roll_deg", X_COLOUR),
            Channel("pitch", "pitch_deg", Y_COLOUR),
            Channel("yaw", "yaw_deg", Z_COLOUR),
            # the yaw the compass alone gives with the estimate's tilt: it parts from the yaw where
            # a disturbance pulls the field (and the engine rightly ignores it)
            Channel("compass yaw", "compass_yaw_deg", NORM_COLOUR),
        )
        # another engine's attitude on the same samples, or the reference (the Replay bar's compare box)
        + tuple(
            Channel(f"{name} compared", f"cmp_{name}_deg", colour, dashed=True, statistics=False)
            for name, colour in (("roll", X_COLOUR), ("pitch", Y_COLOUR), ("yaw", Z_COLOUR))
        ),
        short="Euler ZYX",
    ),
    PlotSpec(
        "quat",
        "Attitude (quaternion, sensor→ENU)",
        "",
        (
            Channel("w", "qw", W_COLOUR),
            Channel("x", "qx", X_COLOUR),
            Channel("y", "qy", Y_COLOUR),
            Channel("z", "qz", Z_COLOUR),
        ),
        short="Quaternion",
    ),
    PlotSpec(
        "lin_acc",
        "Linear acceleration (ENU)",
        "m/s²",
        _xyz("lin_acc_mps2", labels=("E", "N", "U")),
        short="Linear acc.",
    ),
    PlotSpec(
        "vel",
        "Velocity (ENU)",
        "m/s",
        _xyz("vel_mps", labels=("E", "N", "U")) + (Channel("speed", "speed_mps", NORM_COLOUR),),
    ),  # on the ground: a range's mean is the walking speed
    PlotSpec(
        "pos",
        "Position (ENU)",
        "m",
        _xyz("pos_m", labels=("E", "N", "U"))
        + _xyz("true_pos_m", dashed=True, labels=("E ref", "N ref", "U ref")),
    ),  # the truth, when known
    PlotSpec("bias", "Gyro bias estimate", "°/s", _xyz("gyro_bias_dps"), short="Gyro bias"),
    # what the zero-velocity detector compares, so its thresholds (the ZUPT preset) can be judged
    PlotSpec(
        "zupt",
        "Stationary detector (× threshold)",
        "",
        (
            Channel("|‖a‖−1 g|", "zupt_acc_ratio", X_COLOUR),
            Channel("‖ω‖", "zupt_gyro_ratio", Z_COLOUR),
            Channel("threshold", "zupt_threshold", W_COLOUR, dashed=True, statistics=False),
        ),
        ceiling=DETECTOR_CLIP,
        short="Detector",
    ),
    # BROAD's three errors against the log's reference attitude (imuscope.core.analysis.truth)
    PlotSpec(
        "truth",
        "Attitude error vs reference",
        "°",
        (
            Channel("total", "err_total_deg", W_COLOUR),
            Channel("heading", "err_heading_deg", Z_COLOUR),
            Channel("inclination", "err_inclination_deg", X_COLOUR),
        ),
        needs_truth=True,
        short="Error vs ref.",
    ),
    PlotSpec(
        "flags",
        "Flags",
        "",
        (
            Channel("stationary", "flag_stationary", "#5cb85c"),
            Channel("mag disturbed", "flag_mag_disturbed", "#f0ad4e"),
            Channel("acc rejected", "flag_acc_rejected", "#4a90e2"),
            Channel("compass dropout", "flag_mag_dropout", "#9b59b6"),
            Channel("saturated", "flag_saturated", "#e8514a"),
        ),
        lanes=True,
    ),
)


def all_columns() -> tuple[str, ...]:
    """Every display-frame column some plot shows, in table order, without repeats."""
    seen: dict[str, None] = {}
    for spec in PLOTS:
        for channel in spec.channels:
            seen.setdefault(channel.column, None)
    return tuple(seen)


# --- plots of the user's own (View → Plots → New plot…) -------------------------------------
CUSTOM_KEY_PREFIX = "custom:"
CUSTOM_COLOURS = (
    "#e8514a",
    "#5cb85c",
    "#4a90e2",
    "#f0ad4e",
    "#9b59b6",
    "#1abc9c",
    "#e67e22",
    "#c0c0c0",
)
"""Channels of a plot of one's own are told apart by colour, in this order (their source
plots' x/y/z colours would repeat)."""


def channel_choices() -> list[tuple[PlotSpec, Channel]]:
    """Every channel a plot of one's own may take: each plot's own channels (not the constant
    threshold line or the compared attitude, which have no meaning outside their plot)."""
    return [(spec, channel) for spec in PLOTS for channel in spec.channels if channel.statistics]


# how a channel is named in a plot of one's own: "gyro z", "vel E", "yaw"
CHANNEL_PREFIXES = {
    "acc": "acc",
    "gyro": "gyro",
    "mag": "mag",
    "euler": "",
    "quat": "q",
    "lin_acc": "lin",
    "vel": "vel",
    "pos": "pos",
    "bias": "bias",
    "zupt": "detector",
    "truth": "error",
    "flags": "",
}
TITLE_MAX_CHARS = 40


def custom_key(title: str) -> str:
    """The plot key of a plot of one's own titled ``title`` (spaces folded, as it is shown)."""
    return CUSTOM_KEY_PREFIX + " ".join(str(title).split())[:TITLE_MAX_CHARS]


def custom_plot_spec(title: str, columns) -> PlotSpec:
    """A plot titled ``title`` drawing the display-frame ``columns`` (each named after its
    source: "Gyroscope z"); the unit is theirs when they share one. Columns no plot knows (a
    settings file from another version) are left out; ValueError when none is left or the
    title is empty."""
    title = " ".join(str(title).split())[:TITLE_MAX_CHARS]
    if not title:
        raise ValueError("a plot needs a title")
    known = {channel.column: (spec, channel) for spec, channel in channel_choices()}
    chosen = [known[column] for column in dict.fromkeys(columns) if column in known]
    if not chosen:
        raise ValueError(f"plot {title!r}: none of its channels is known")
    channels = tuple(
        Channel(
            f"{CHANNEL_PREFIXES.get(spec.key, spec.key)} {channel.label}".strip(),
            channel.column,
            CUSTOM_COLOURS[index % len(CUSTOM_COLOURS)],
        )  # solid: dashed is for a reference beside its estimate
        for index, (spec, channel) in enumerate(chosen)
    )
    units = {spec.unit for spec, _ in chosen}
    return PlotSpec(
        custom_key(title),
        title,
        units.pop() if len(units) == 1 else "",
        channels,
        needs_truth=any(spec.needs_truth for spec, _ in chosen),
    )
