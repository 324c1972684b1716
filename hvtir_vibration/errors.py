"""The project's user-facing error types.

Anything raised as an :class:`HvtirError` is bad input (a config, a bag, a parameter):
the command line prints its message on one line and exits non-zero, and nodes log it and
keep running.  Anything else is a bug and keeps its traceback.
"""


class HvtirError(Exception):
    """Bad input, with a message that names what is wrong."""


class ConfigError(HvtirError):
    """A model, sensor or node configuration is invalid."""
