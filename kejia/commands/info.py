"""``kejia info``: topics, schemas, counts, rates, duration, drops and metadata of MCAP files."""

from __future__ import annotations

import argparse
import sys

NAME = "info"
HELP = ("show what MCAP files hold (files of other tools and damaged files too); "
        "--check validates every record and CRC")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="MCAP files, or folders of them (e.g. the parts of a split "
                             "recording: a total is shown and missing parts are named)")
    parser.add_argument("--json", action="store_true", help="machine-readable JSON output")
    parser.add_argument("--check", action="store_true",
                        help="validate every record and every chunk's CRC (like `mcap "
                             "doctor`); exit status 1 when a problem is found (default: off)")


def run(args: argparse.Namespace) -> int:
    import json

    from recorder.check import check_file
    from recorder.errors import RecorderError
    from recorder.info import combine, format_info, format_total, read_info
    from recorder.split import resolve_inputs

    inputs = resolve_inputs(args.files)
    for warning in inputs.warnings:
        print(f"kejia info: warning: {warning}", file=sys.stderr)
    status = 0
    infos = []
    reports: list[str] = []
    checks = []
    for path in inputs.files:
        try:  # every file is reported, whatever happened to the one before
            info = read_info(path)
            infos.append(info)
            if args.check:
                check = check_file(path)
                checks.append(check)
                status = status if check.ok else 1
                reports.append(format_info(info) + "\ncheck:       " + check.summary())
            else:
                reports.append(format_info(info))
        except (RecorderError, OSError) as err:
            print(f"kejia info: error: {err}", file=sys.stderr)
            status = 1
    total = combine(infos, inputs.warnings) if len(infos) > 1 or inputs.warnings else None
    if args.json:
        data = [i.to_json_dict() for i in infos]
        for d, c in zip(data, checks, strict=False):
            d["check"] = {"ok": c.ok, "problems": [*map(str, c.problems)],
                          "damage": [x.describe() for x in c.damage]}
        if len(args.files) == 1 and len(data) == 1 and total is None:
            print(json.dumps(data[0], indent=2))
        else:
            out = {"files": data, "total": total.to_json_dict() if total else None}
            print(json.dumps(out, indent=2))
    else:
        if total is not None:
            reports.append(format_total(total))
        if reports:
            print("\n\n".join(reports))
    return status
