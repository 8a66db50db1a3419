"""imuscope's application layer: the command line (``imuscope.app.cli``) and the Qt GUI (``imuscope.app.gui``).

Importing ``app`` does not import Qt; only the GUI modules do, so CLI commands start fast.
"""
