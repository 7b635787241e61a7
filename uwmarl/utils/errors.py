"""User-facing errors.

Entry points catch :class:`ConfigError` (a ``ValueError``) and print its one-line message instead of
a traceback, so every message must name the offending key, value or file.
"""


class ConfigError(ValueError):
    """Invalid user input: a config value, a file or an argument. The message is one line."""


class TrainingDiverged(ValueError):
    """A loss became non-finite; the message is one line and names the loss and the checkpoint."""


def compile_failure(err: Exception, key: str) -> ConfigError | None:
    """The one-line :class:`ConfigError` for a ``torch.compile`` failure (a Dynamo or Inductor
    error) under the config switch ``key``, or ``None`` when ``err`` is no compiler error."""
    import torch
    from torch._dynamo.exc import TorchDynamoException

    inductor = getattr(getattr(torch, "_inductor", None), "exc", None)
    known = (TorchDynamoException,) + ((inductor.InductorError,) if inductor and hasattr(
        inductor, "InductorError") else ())
    if not isinstance(err, known):
        return None
    first = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return ConfigError(f"{key}=true: torch.compile failed ({type(err).__name__}: {first[:200]}); "
                       f"use {key}=false")


def first_compiled_call(fn, key: str, *args):
    """``fn(*args)`` for a call that compiles (the first of a ``torch.compile``'d function): a
    compiler failure becomes :func:`compile_failure`'s one-line error for the switch ``key``."""
    try:
        return fn(*args)
    except Exception as err:  # noqa: BLE001 - any compiler failure becomes one line
        failure = compile_failure(err, key)
        if failure is None:
            raise
        raise failure from None
