"""Helpers shared by the example scripts: where figures go.

Every example saves its figures into one folder: the first command-line argument,
else the environment variable ``OCPSTAB_EXAMPLES_OUT``, else
``<temp>/ocpstab-examples-output``.  It prints ``figure: PATH`` for each figure.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # examples never open windows

ENV = "OCPSTAB_EXAMPLES_OUT"


def output_dir() -> Path:
    """The output folder (created if needed)."""
    if len(sys.argv) > 1:
        folder = Path(sys.argv[1])
    elif os.environ.get(ENV):
        folder = Path(os.environ[ENV])
    else:
        folder = Path(tempfile.gettempdir()) / "ocpstab-examples-output"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def save(fig, name: str) -> Path:
    """Save `fig` as ``name`` in the output folder and print its path."""
    from ocpstab.plots import save_figure

    path = save_figure(fig, output_dir() / name, dpi=110)
    print(f"figure: {path}")
    return path


def reversals(y, rel_floor: float = 1e-6) -> int:
    """Count sign reversals of the increments of `y` above a noise floor.

    A crude count for the examples only (ocpstab's oscillation index is in
    :mod:`ocpstab.oscillation`): an increment counts if it exceeds `rel_floor`
    times the largest |y|, so round-off never counts.
    """
    import numpy as np

    y = np.asarray(y, dtype=float).ravel()
    d = np.diff(y)
    d = d[np.abs(d) > rel_floor * max(float(np.max(np.abs(y))), 1e-300)]
    s = np.sign(d)
    return int(np.sum(s[1:] != s[:-1]))
