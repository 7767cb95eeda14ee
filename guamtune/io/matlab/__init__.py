"""A reader of the MATLAB subset NASA's GUAM sources are written in (nothing GUAM-specific).

:mod:`~guamtune.io.matlab.source` splits a file into statements and tokens; :mod:`~guamtune.io.matlab.expressions`
parses polynomial right-hand sides and evaluates the assignments of a script.
"""
