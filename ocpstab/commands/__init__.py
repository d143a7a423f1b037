"""Sub-commands of the ``ocpstab`` command line, one module each.

Each module has ``register(subparsers)``, which adds its parser and sets
``run`` as the parser's default: ``run(args) -> int``.
"""

from __future__ import annotations

from . import compare, completion, models, onset, phase, reproduce, solve, stability

#: The registered command modules, in the order ``ocpstab --help`` lists them.
COMMANDS = [solve, compare, stability, onset, phase, models, reproduce, completion]
