"""Errors the DEM raises; the CLI prints them without a traceback and exits 2."""


class DEMInputError(ValueError):
    """Bad input: names the file or option, the key and what was expected."""


class TimeStepError(DEMInputError):
    """A time step above the stability bound was requested."""


class UnstableRunError(RuntimeError):
    """A run produced non-finite values; the state up to the failure is kept."""
