"""``tools/ros2run tvc_bringup keys create|check DIR``: the graph's authentication keys.

``create`` writes one random key per signing node
(:data:`tvc_runtime.authentication.SENDERS`) into ``DIR`` (files 0600, the
directory 0700) and refuses to replace existing keys without ``--force``;
``check`` says whether every key is there and private.  The nodes read the
keys from the directory given as ``key_dir:=DIR`` (graph) or
``-p auth.key_dir:=DIR`` (one node); the keys never pass through a command
line or a parameter value.  Exit status 0, or 1 with the problem named.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from tvc_runtime.authentication import SENDERS, check_keys, create_keys


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='keys', description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    create = sub.add_parser('create', help='write a new key per sender (0600 files, 0700 directory)')
    create.add_argument('dir')
    create.add_argument('--force', action='store_true', help='replace existing keys')
    check = sub.add_parser('check', help='check that every key exists and only you can read it')
    check.add_argument('dir')
    args = parser.parse_args(argv)
    if args.command == 'create':
        try:
            paths = create_keys(args.dir, force=args.force)
        except (FileExistsError, OSError) as exc:
            print(f'keys: {exc}', file=sys.stderr)
            return 1
        print(f'keys: {len(paths)} keys ({", ".join(SENDERS)}) written to {paths[0].parent}')
        return 0
    problems = check_keys(args.dir)
    for p in problems:
        print(f'keys: {p}', file=sys.stderr)
    if not problems:
        print(f'keys: {len(SENDERS)} keys in {args.dir}, private to this user')
    return 1 if problems else 0


if __name__ == '__main__':
    raise SystemExit(main())
