from typing import Optional

import numpy.typing as npt

from ._hoverplan import (
    BatchResult as BatchResult,
    HoverplanError as HoverplanError,
    MeshError as MeshError,
    Plan as Plan,
    PlanFileError as PlanFileError,
    QueryError as QueryError,
    Scenario as Scenario,
    ScenarioError as ScenarioError,
    VerifyResult as VerifyResult,
    __version__ as __version__,
    builtin_names as builtin_names,
    load_plan as load_plan,
    plan as plan,
    verify as verify,
)

def plan_batch(
    scenario: Scenario, queries: npt.ArrayLike, seeds: Optional[npt.ArrayLike] = None, threads: Optional[int] = None
) -> BatchResult: ...
