"""What the benchmark tools print and write: a markdown table on stdout, the figures as JSON."""

import json
from pathlib import Path
from typing import Any, Optional, Sequence


def print_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a markdown table (the form docs/benchmark.md takes the figures in)."""
    print('| ' + ' | '.join(headers) + ' |')
    print('|' + '---|' * len(headers))
    for row in rows:
        print('| ' + ' | '.join(str(cell) for cell in row) + ' |')


def write_json(path: Optional[Path], data: Any) -> None:
    """Write `data` as indented JSON to `path`, its folder made; nothing when `path` is None."""
    if path is None:
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2))
