"""The one measured file of run times that the documentation quotes: ``docs/snippets/timings.md``.

Each benchmark run with ``--write`` replaces its own section of that file (between pymdownx.snippets section
markers, ``<!-- --8<-- [start:NAME] -->`` … ``[end:NAME]``), headed by the date, the machine's cores and load
average and the command that measured it; the pages include a section with ``--8<-- "docs/snippets/timings.md:NAME"``.
No page states a run time of its own.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import re
import sys
from pathlib import Path

FILE = Path(__file__).resolve().parents[1] / "docs" / "snippets" / "timings.md"
HEAD = (
    "<!-- Written by benchmarks/*.py --write (benchmarks/_timings.py): do not edit by hand. -->\n"
    "<!-- Each section is included where the documentation quotes its figures. -->\n"
)


def machine() -> str:
    """Date, cores, load average and versions, for the heading of a section."""
    import casadi
    import numpy

    load = os.getloadavg()
    day = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d")
    return (
        f"Measured {day} on {os.cpu_count()} cores (load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
        f"over 1 / 5 / 15 min), CasADi {casadi.__version__}, numpy {numpy.__version__}, "
        f"Python {platform.python_version()}"
    )


def write_section(name: str, body: str, command: str | None = None) -> Path:
    """Replace (or add) section `name` of the timings file with `body`, under the machine's heading."""
    command = command or "python " + " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]])
    text = FILE.read_text(encoding="utf-8") if FILE.is_file() else HEAD
    block = (
        f"<!-- --8<-- [start:{name}] -->\n"
        f"*{machine()}, by `{command}`.*\n\n{body.strip()}\n"
        f"<!-- --8<-- [end:{name}] -->\n"
    )
    key = re.escape(name)
    pattern = re.compile(rf"<!-- --8<-- \[start:{key}\] -->\n.*?<!-- --8<-- \[end:{key}\] -->\n", re.S)
    text = pattern.sub(lambda _m: block, text) if pattern.search(text) else text.rstrip("\n") + "\n\n" + block
    FILE.parent.mkdir(parents=True, exist_ok=True)
    FILE.write_text(text, encoding="utf-8")
    return FILE
