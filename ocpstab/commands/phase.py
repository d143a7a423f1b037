"""``ocpstab phase``: the (α, Δt) phase diagram of a sweep, resumable and parallel."""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable

from .._format import fmt_count
from ..errors import InputError
from ..scheme import RK_SCHEME_NAMES, as_tau_scheme
from ..sweep._spec import names_a_tableau, scheme_entry
from ._common import add_model_argument, parse_sets


def _list(text: str, argument: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"`{argument}` expects a comma-separated list, got {text!r}")
    return items


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "phase",
        help="sweep an (alpha, dt) grid and draw the phase diagram",
        description="Sweep a log-spaced (α, Δt) grid; write phase.csv, phase.json, phase.png (and phase.jsonl, the "
        "resume file) in --out.",
    )
    add_model_argument(p)
    p.add_argument("--method", default="indirect", help="indirect, direct or both: indirect,direct (default: indirect)")
    p.add_argument(
        "--tau",
        default=None,
        help="comma-separated tau values or iE, MP, eE, e.g. MP,iE (default: 0.5 unless --scheme is given)",
    )
    p.add_argument(
        "--scheme",
        default=None,
        metavar="NAME[,NAME]",
        help=f"comma-separated Runge-Kutta schemes instead of --tau: {', '.join(RK_SCHEME_NAMES)}, or NAME-nodes "
        "(controls at the nodes, --method direct only) (default: none)",
    )
    p.add_argument(
        "--alpha", required=True, metavar="LO:HI:COUNT", help="COUNT log-spaced alpha values from LO to HI (required)"
    )
    p.add_argument(
        "--dt",
        required=True,
        metavar="LO:HI:COUNT",
        help="COUNT log-spaced dt values, each rounded to divide T (required)",
    )
    p.add_argument("--out", "-o", required=True, metavar="DIR", help="output folder (required)")
    p.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=None,
        metavar="K",
        help="worker processes (default: the CPU count, capped at the columns of work; 1 runs in this process)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask distributed scheduler address (default: none, a local process pool)",
    )
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out (default: off)")
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite phase.csv, phase.json, phase.png left in --out by a run without phase.jsonl (default: off)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar (default: a bar on a terminal)")
    p.set_defaults(run=run)


def _figure_writer(name: str) -> Callable:
    """phase.png of a finished sweep, in its folder (atomically)."""

    def write(sweep) -> None:
        from ..plots import plot_phase, plt, save_figure

        fig = plot_phase(sweep.records, sweep.theory, title=f"{name}: phase diagram (α, Δt)")
        try:
            save_figure(fig, sweep.folder / "phase.png", dpi=130)
        finally:
            plt.close(fig)

    return write


def _schemes(args: argparse.Namespace) -> list[float | str]:
    """The sweep's schemes: the --tau values, or the --scheme names (not both)."""
    if args.tau is not None and args.scheme is not None:
        raise InputError("give the schemes once: either --tau (tau-schemes) or --scheme (Runge-Kutta schemes)")
    if args.scheme is None:
        return [as_tau_scheme(t).tau for t in _list(args.tau or "0.5", "--tau")]
    out: list[float | str] = []
    for name in _list(args.scheme, "--scheme"):
        try:
            out.append(scheme_entry(name, "--scheme"))
        except InputError:
            if names_a_tableau(name):  # a preset with a pairing or controls it cannot take: its own reason
                raise
            raise InputError(
                f"`--scheme` must list names among {', '.join(RK_SCHEME_NAMES)} (or NAME-nodes), got {name!r}"
            ) from None
    return out


def run(args: argparse.Namespace) -> int:
    from ..models import load_model
    from ..sweep import parse_range, run_sweep

    methods = _list(args.method, "--method")
    taus = _schemes(args)
    alpha = parse_range(args.alpha, "--alpha")
    dt = parse_range(args.dt, "--dt")
    overrides = parse_sets(args.sets)
    if "alpha" in overrides:
        raise InputError("`--set alpha=...` is refused: alpha is swept; give its range with --alpha LO:HI:N")
    if not args.out.strip():
        raise InputError(f"`--out` must name a folder, got {args.out!r}")
    problem = load_model(args.model)
    sweep = run_sweep(
        problem,
        methods=methods,
        taus=taus,
        alpha=alpha,
        dt=dt,
        overrides=overrides,
        out=args.out,
        jobs=args.jobs,
        scheduler=args.scheduler,
        resume=args.resume,
        force=args.force,
        progress=not args.no_progress,
        factory=functools.partial(load_model, problem.source or args.model),
        plot=_figure_writer(problem.name),
        on_note=lambda note: print(f"note: {note}", file=sys.stderr, flush=True),  # before the bar, as they come
    )
    failed = sum(1 for r in sweep.records if r["observed_class"] == "failed")
    print(
        f"{fmt_count(len(sweep.records), 'point')} in {sweep.seconds:.1f} s ({failed} failed); "
        f"wrote {sweep.folder}/phase.csv, phase.json, phase.png"
    )
    return 0
