"""Unit constants (method §0): the only place feet and knots appear."""

FT_M = 0.3048
KT_MPS = 1852.0 / 3600.0
G0_MPS2 = 9.80665
