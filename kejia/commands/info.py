"""``kejia info``: topics, schemas, counts, rates, duration, drops and metadata of MCAP files."""

from __future__ import annotations

import argparse

NAME = "info"
HELP = "show what an MCAP file holds (works on files of other tools and damaged files)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help="MCAP files")
    parser.add_argument("--json", action="store_true", help="machine-readable JSON output")


def run(args: argparse.Namespace) -> int:
    import json

    from recorder.info import format_info, read_info

    infos = [read_info(path) for path in args.files]
    if args.json:
        data = [i.to_json_dict() for i in infos]
        print(json.dumps(data[0] if len(data) == 1 else data, indent=2))
    else:
        print("\n\n".join(format_info(i) for i in infos))
    return 0
