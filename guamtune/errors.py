"""Exceptions that mean *bad input*: the CLI turns them into a one-paragraph message and exit code 2."""


class GuamtuneInputError(ValueError):
    """Bad user input: a missing or malformed file, an unknown key, a value out of range.

    The message names the file and the key so that the user can fix it without a traceback.
    """


class GuamDataError(GuamtuneInputError):
    """The GUAM database directory is missing, incomplete or malformed."""
