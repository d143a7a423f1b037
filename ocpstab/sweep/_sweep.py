"""The outcome of a sweep: its spec, its records and notes, the theory curves, and its views."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._format import Summarised
from ..problem import Problem
from ._spec import SweepSpec
from ._views import html, plot, summary, theory_for

__all__ = ["Sweep"]


@dataclass(frozen=True, repr=False)
class Sweep:
    """A finished (or resumed and finished) sweep.

    Attributes
    ----------
    spec : SweepSpec
    records : tuple of dict
        One per point, with the keys `FIELDS`, sorted by method, τ, N, α.
    notes : tuple of str
        Δt roundings, repeated arguments, a dropped torn line and the like.
    seconds : float
        Wall time of this run (not of the points resumed from the file).
    folder : Path or None
        The output folder, if any.
    theory : tuple of dict
        Theoretical onset curves α(Δt) per method and τ (linear-quadratic models, with
        an output folder); empty otherwise.
    """

    spec: SweepSpec
    records: tuple[dict[str, Any], ...]
    notes: tuple[str, ...]
    seconds: float
    folder: Path | None
    theory: tuple[dict[str, Any], ...] = ()

    def __repr__(self) -> str:
        """One line: the model, methods, schemes, grid, the points by observed class, the time."""
        return Summarised.__repr__(self)

    def _summary(self) -> tuple[str, list[tuple[str, str]]]:
        return summary(self)

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: the summary, the classes per method and scheme, the notes."""
        return html(self)

    def with_theory(self, problem: Problem | None = None) -> Sweep:
        """This sweep with its theoretical onset curves attached (`theory`), for a linear-quadratic model.

        Parameters
        ----------
        problem : Problem, optional
            The model swept.  Default: the model the spec names, if it is a built-in model or a
            model file loaded in this process (`ocpstab._named.named_problem`).

        Returns
        -------
        Sweep
            The same sweep with `theory` filled (unchanged if it has curves already, or none apply:
            the reason is added to `notes`).
        """
        curves, notes = theory_for(self, problem)
        return Sweep(self.spec, self.records, (*self.notes, *notes), self.seconds, self.folder, curves)

    def plot(self, problem: Problem | None = None, *, title: str | None = None) -> Any:
        """The (α, Δt) phase diagram of the records under the theoretical onset curves: a matplotlib Figure.

        The curves are `theory` when attached, else computed (as `with_theory`) for `problem`,
        by default the model the spec names; without a linear-quadratic model there are none.

        Parameters
        ----------
        problem : Problem, optional
        title : str, optional

        Returns
        -------
        matplotlib.figure.Figure
        """
        return plot(self, problem, title)
