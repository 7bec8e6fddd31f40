"""Matplotlib figures of the toolbox (figures only: every number comes from the library).

Each function takes library results and returns a ``matplotlib.figure.Figure``; it never
computes physics and never picks a backend (the CLI uses Agg; tests run headless).
"""
