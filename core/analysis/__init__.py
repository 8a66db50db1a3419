"""Figures about a recording or a run: Allan deviation, spectra, engine scores against a truth,
the HTML report and its SVG charts.
"""
