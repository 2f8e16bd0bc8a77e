"""Rendering of tables, figures and the comparison with the published paper."""
