"""Columns of the CSV v1 log beyond the fixed ones of interfaces.md (which allows new ones).

Outside the ``imuscope.core.logs`` package on purpose: the recorder needs the names, and importing the
package would load every log reader when the window starts."""

MARKER_COLUMN = "marker"
"""A recording made in the app: a marker's number (1, 2, …) on the sample recorded right after the
user pressed M, else empty. Other readers keep it as an extra column."""
