"""``python -m isolator_opt``: the same as the ``isolator-opt`` command."""

from .cli import __main__  # noqa: F401  (runs it)
