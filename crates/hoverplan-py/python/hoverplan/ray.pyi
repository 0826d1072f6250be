from typing import Any, Optional, Sequence, Union

from . import Scenario

QUERY_COLUMNS: tuple[str, ...]
RESULT_COLUMNS: tuple[str, ...]

class Planner:
    scenario: Scenario
    threads: Optional[int]
    def __init__(self, scenario_path: Union[str, Scenario], threads: Optional[int] = 1) -> None: ...
    def __call__(self, batch: Any) -> dict[str, Any]: ...

def plan_dataset(
    worlds: Sequence[Union[str, Scenario]],
    queries: Any,
    *,
    threads: Optional[int] = 1,
    concurrency: Optional[int] = None,
    batch_size: int = 64,
) -> Any: ...
