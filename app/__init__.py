"""imuscope's application layer: the command line (``app.cli``) and the Qt GUI (``app.gui``).

Importing ``app`` does not import Qt; only the GUI modules do, so CLI commands start fast.
"""
