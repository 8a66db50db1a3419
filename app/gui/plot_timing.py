"""How often the plots change while data moves (live and on a replay): one place for both."""

PLOTS_PER_FRAME = 2  # live plots redrawn per display frame, in turn, at ~60 frames/s …
PLOT_REDRAWS_PER_S = (
    120.0  # … for this many plots a second down to 40 frames/s (a slower frame redraws more) …
)
MAX_PLOTS_PER_FRAME = (
    3  # … but never more than this: on a starved CPU the plots slow down, the frames do not
)
Y_FIT_INTERVAL_S = (
    0.5  # how often the plots' y ranges follow the data (a range change redraws axes)
)
READOUT_INTERVAL_S = (
    0.2  # how often the plots' value readouts change while data moves (rich text re-layout)
)
