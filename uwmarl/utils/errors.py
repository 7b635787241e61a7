"""User-facing errors.

Entry points catch :class:`ConfigError` (a ``ValueError``) and print its one-line message instead of
a traceback, so every message must name the offending key, value or file.
"""


class ConfigError(ValueError):
    """Invalid user input: a config value, a file or an argument. The message is one line."""


class TrainingDiverged(ValueError):
    """A loss became non-finite; the message is one line and names the loss and the checkpoint."""
