"""stmpc: self-triggered model predictive control under signal temporal logic tasks.

The method is the one of "Self-Triggered Model Predictive Control for Signal Temporal Logic
Tasks"; the definitions it relies on are made precise in the project's design notes. Importing
this package is cheap: solvers and optional backends are imported only when used.
"""

from stmpc.errors import ScenarioError, SolverError, SpecError, StmpcError

__version__ = "0.1.0"

__all__ = ["ScenarioError", "SolverError", "SpecError", "StmpcError", "__version__"]
