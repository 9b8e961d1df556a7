"""Compare two ccpp-bench results.json files path by path: did a change alter any play.

    python scripts/same_paths.py out/before/results.json out/after/results.json

Prints one line a policy; exits 1 when a policy's paths differ or its episodes do not match.
"""

import json
import sys


def main(before_path: str, after_path: str) -> int:
    before = json.load(open(before_path))['episodes']
    after = json.load(open(after_path))['episodes']
    differs = False
    for name, episodes in before.items():
        theirs = after.get(name, [])
        same = len(theirs) == len(episodes) and all(
            a['map_id'] == b['map_id'] and a['path'] == b['path']
            for a, b in zip(episodes, theirs))
        differs |= not same
        print(f'{name:20s} {"same paths" if same else "DIFFERENT"} in {len(episodes)} episodes')
    return 1 if differs else 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:3]))
