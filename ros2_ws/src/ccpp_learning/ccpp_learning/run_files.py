"""What the training tools share: a command line from a config dataclass, and a run's CSV log."""

import argparse
import csv
from dataclasses import asdict
from pathlib import Path
from typing import Any, Dict, Optional, Sequence, Tuple, Type, TypeVar

Config = TypeVar('Config')


def parse_config(config_type: Type[Config], prog: str, doc: str,
                 argv: Optional[Sequence[str]] = None) -> Tuple[Config, Path]:
    """Return the config that `argv` gives (one --option per field) and the --runs folder."""
    parser = argparse.ArgumentParser(prog=prog, description=doc.split('\n')[0])
    for name, value in asdict(config_type()).items():
        parser.add_argument('--' + name.replace('_', '-'), type=type(value), default=value)
    parser.add_argument('--runs', type=Path, default=Path('runs'))
    args = vars(parser.parse_args(argv))
    runs = args.pop('runs')
    return config_type(**args), runs


def append_row(path: Path, row: Dict[str, Any]) -> None:
    """Append `row` to the CSV log at `path`, with a header line when the file is new.

    A log begun by an older version keeps its columns: a column it lacks is left out of the
    rows appended to it, so a resumed run's log stays readable.
    """
    first = not path.exists()
    fields = list(row)
    if not first:
        with open(path, newline='') as stream:
            fields = next(csv.reader(stream), fields)
    with open(path, 'a', newline='') as stream:
        writer = csv.DictWriter(stream, fieldnames=fields, extrasaction='ignore')
        if first:
            writer.writeheader()
        writer.writerow(row)
