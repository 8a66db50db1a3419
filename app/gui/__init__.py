"""imuscope's desktop app (Qt via PySide6, pyqtgraph, OpenGL). Nothing in ``core`` imports this.

Modules: ``main_window`` (the window), ``scene3d`` (the OpenGL view), ``plots`` + ``plot_table``
(the live plots, described as data), ``transport`` (replay controls), ``live_source`` (device →
reader thread → ring buffer), ``workers`` (log loading and processing off the GUI thread),
``backend`` (pipeline and log access), ``display_frame`` and ``buffers`` (Qt-free helpers).
"""
