"""The HTTP routes, one router per resource. Each reaches the job store, the settings and the engine pool
through the dependencies of :mod:`service.api.deps`, never through module state."""
from __future__ import annotations

from service.api import analyses, designs, events, exports, models, msf, ops, patterns, simulations, thresholds

ROUTERS = (ops.router, models.router, analyses.router, patterns.router, msf.router, thresholds.router, designs.router,
           simulations.router, events.router, exports.router)
