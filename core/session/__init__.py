"""The live and replay session's model, Qt-free: what the window shows, computed headless.

``live_source`` (a device opened, its reader thread, ring buffer, recorder and attach watcher),
``backend`` (the pipeline and engine choices the window offers), ``buffers`` (fixed-size plot
columns), ``display_frame`` (samples and results → the plots' columns), ``plot_table`` (the plots
described as data) and ``range_stats`` (a time range's statistics). The window (``imuscope.app.gui``)
draws what these compute; the tests run them without a display.
"""
