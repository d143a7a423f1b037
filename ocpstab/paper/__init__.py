"""The paper reproduction (``ocpstab reproduce``): Figs. 1-5, the Runge–Kutta and heat sections, the REPORT.

Built on the public API only.  The modules:

- [ocpstab.paper.run][]: `reproduce`, the whole run;
- [ocpstab.paper.plan][]: the grids of the full run and of the quick one;
- [ocpstab.paper.figures][]: Figs. 1-3 (the jellyfish);
- [ocpstab.paper.pendulum][]: the pendulum study of Sec. 4 and Fig. 4;
- [ocpstab.paper.findings][]: onsets, convergence orders and the iE blow-up, beyond the paper;
- [ocpstab.paper.report][]: the text of REPORT.md;
- [ocpstab.paper.output][]: the staging folder, its installation as one set, MANIFEST.json.
"""

from __future__ import annotations

from .output import verify
from .plan import FULL, QUICK, Plan
from .run import reproduce

__all__ = ["FULL", "QUICK", "Plan", "reproduce", "verify"]
