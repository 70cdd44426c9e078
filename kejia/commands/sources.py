"""``kejia sources``: the registered sources that ``kejia record --source NAME`` opens."""

from __future__ import annotations

import argparse

NAME = "sources"
HELP = ("list the registered sources of recordings (kejia record --source NAME) and the "
        "live devices of robot configurations (kejia record --robot)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="machine-readable JSON output")


def _plain(doc: str) -> str:
    """The first paragraph of a docstring, without reStructuredText markup, on one line."""
    import re

    text = doc.strip().split("\n\n")[0]
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    return " ".join(text.replace("``", "").split())


def _describe(name: str) -> dict[str, str]:
    import inspect

    from recorder.sources import SOURCES, resolve_source

    entry = SOURCES[name]
    factory = resolve_source(name)
    reference = entry if isinstance(entry, str) else (
        f"{getattr(entry, '__module__', '?')}:{getattr(entry, '__qualname__', repr(entry))}")
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):  # a callable without a signature
        params = None
    options = "..." if params is None else ", ".join(
        f"**{p.name}" if p.kind is p.VAR_KEYWORD else f"*{p.name}" if p.kind is p.VAR_POSITIONAL
        else p.name if p.default is p.empty else f"{p.name}={p.default!r}" for p in params)
    from recorder.live.device import makes_device

    return {"name": name, "kind": "live device" if makes_device(factory) else "source",
            "factory": reference, "options": options,
            "description": _plain(inspect.getdoc(factory) or "")}


def run(args: argparse.Namespace) -> int:
    import json
    import textwrap

    from recorder.sources import source_names

    rows = [_describe(name) for name in source_names()]
    # sources first, then the robot's live devices (kejia record --robot)
    rows.sort(key=lambda r: (r["kind"] == "live device", r["name"]))
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        kind = ", live device" if r["kind"] == "live device" else ""
        print(f"{r['name']}  ({r['factory']}{kind})")
        print(f"  options: {r['options'] or 'none'} (kejia record --source-option KEY=VALUE)")
        if r["description"]:
            print(textwrap.fill(r["description"], width=88, initial_indent="  ",
                                subsequent_indent="  "))
    return 0
