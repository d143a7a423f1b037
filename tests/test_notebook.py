"""The notebook of examples/ runs from top to bottom and shows its figures (nbclient, a real Jupyter kernel).

``examples/tour.ipynb`` solves, compares, sweeps and plots the jellyfish and the heat model; each of its cells
checks what it prints against an independent reference (closed forms, closed-form thresholds, a convergence
rate), so a cell that raises fails this test.  The documentation renders the same notebook executed
(mkdocs-jupyter).
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "tour.ipynb"


def test_the_notebook_runs_and_draws_its_figures(tmp_path, monkeypatch):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not cell.get("outputs") for cell in nb.cells if cell.cell_type == "code"), "commit it without outputs"
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline backend draws the figures
    monkeypatch.setenv("PYTHONWARNINGS", "ignore")
    resources = {"metadata": {"path": str(tmp_path)}}
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources=resources)
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 4, f"{len(images)} figures shown"  # solve, comparison, phase diagram, heat maps
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "rate 2.0" in text and "'direct': 0.0" in text, text
