"""Examples shown at the end of each command's ``--help`` (its epilog); every line parses as written."""

from __future__ import annotations

#: Command (``ocpstab`` itself first) → example lines, each parsing with `ocpstab.cli.build_parser` (a redirection
#: is the shell's).
EXAMPLES: dict[str, tuple[str, ...]] = {
    "ocpstab": (
        "ocpstab models",
        "ocpstab solve jellyfish --tau MP --alpha 1e-2 --dt 0.1",
        "ocpstab compare jellyfish --tau iE --alpha 1e-3 --dt 0.25",
        "ocpstab phase jellyfish --tau MP,iE --alpha 1e-4:1e-1:20 --dt 0.01:0.5:20 --out phase-jelly",
        "ocpstab solve --help",
    ),
    "solve": (
        "ocpstab solve jellyfish --tau MP --alpha 1e-2 --dt 0.1",
        "ocpstab solve heat:nx=50 --method direct --tau 0.5 --alpha 1e-2 --dt 0.01 --plot heat.png",
        "ocpstab solve pendulum --scheme gauss2 --alpha 1e-2 --dt 0.05 --json result.json",
    ),
    "compare": (
        "ocpstab compare jellyfish --tau MP --alpha 1e-2 --dt 0.1",
        "ocpstab compare jellyfish --tau iE --alpha 1e-3 --dt 0.25 --plot compare.png --json compare.json",
    ),
    "stability": (
        "ocpstab stability jellyfish --tau MP --alpha 1e-3 --dt 0.25",
        "ocpstab stability jellyfish --tau iE --alpha 1e-3 --dt 0.5 --method direct --json -",
    ),
    "onset": (
        "ocpstab onset jellyfish --method indirect --tau MP --dt 0.1",
        "ocpstab onset heat:nx=20 --method direct --tau iE --dt 0.05 --alpha-range 1e-6:1",
    ),
    "phase": (
        "ocpstab phase jellyfish --tau MP,iE --alpha 1e-4:1e-1:20 --dt 0.01:0.5:20 --out phase-jelly",
        "ocpstab phase jellyfish --tau MP,iE --alpha 1e-4:1e-1:20 --dt 0.01:0.5:20 --out phase-jelly --resume",
        "ocpstab phase jellyfish --method direct --scheme gauss2,radau3 --alpha 1e-4:1e-1:10 --dt 0.02:0.5:10 "
        "--out phase-rk --jobs 2",
    ),
    "models": (
        "ocpstab models",
        "ocpstab models heat:nx=20",
        "ocpstab models path/to/my_model.py:PROBLEM",
    ),
    "reproduce": (
        "ocpstab reproduce --out results",
        "ocpstab reproduce --quick --out quick-results",
    ),
    "completion": (
        "ocpstab completion bash > ~/.local/share/bash-completion/completions/ocpstab",
        "ocpstab completion zsh > ~/.zfunc/_ocpstab",
        'eval "$(ocpstab completion bash)"',
    ),
}

#: The first line of every epilog (`HelpFormatter` keeps the lines after it as they are).
HEADING = "examples:"


def epilog(command: str) -> str:
    """The examples of `command` as its parser's epilog."""
    return HEADING + "\n" + "\n".join(f"  {line}" for line in EXAMPLES[command])
