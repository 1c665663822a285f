"""robomech: performance improvement of robotic mechanisms.

Three routes, one package: synthesis design of parallel/hybrid manipulators
(:mod:`robomech.synthesis`), dynamic balancing of linkages
(:mod:`robomech.balancing`) and adaptive control of serial arms
(:mod:`robomech.control`). Everything is in SI units and radians.

Heavy modules are imported lazily so that ``import robomech`` and the CLI stay fast.
"""

__version__ = "0.1.0"

from robomech.core.errors import (  # noqa: E402,F401  (light module, re-exported)
    ConfigError,
    ModelValidationError,
    RobomechError,
    SimulationDivergedError,
    SingularityError,
    UnreachablePoseError,
)
