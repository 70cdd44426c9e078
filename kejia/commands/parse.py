"""``kejia parse TEXT``: ranked parses of a sentence with derivations and logical forms."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from kejia.commands._inputs import load_parser

if TYPE_CHECKING:
    from pipeline.language import SemanticParser

NAME = "parse"
HELP = ("parse a sentence into ranked logical forms (CCG semantic parser); exit status 1: "
        "no parse, 3: the best reading skipped content words")

INCOMPLETE_STATUS = 3
"""Exit status when the best reading is incomplete (it skipped a content word)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", nargs="+", metavar="TEXT",
                        help="the sentence (several arguments are joined by spaces); '-' "
                             "reads one sentence a line from standard input")
    parser.add_argument("-k", "--k", type=int, default=5, metavar="N",
                        help="how many parses to show (default 5)")
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (.json from 'kejia annotate train') or lexicon "
                             "(.ccg); default: the seed lexicon")
    parser.add_argument("--no-derivation", action="store_true",
                        help="leave the derivation trees out of the text output")
    parser.add_argument("--json", action="store_true",
                        help="machine-readable output (see docs/language.md)")


def run(args: argparse.Namespace) -> int:
    import sys

    from pipeline.language.errors import LanguageError

    if args.k < 1:
        raise LanguageError(f"--k must be at least 1, got {args.k}")
    parser = load_parser(args.model)
    if args.text == ["-"]:
        # one sentence a line; JSON Lines with --json; status 1 if any line did not parse,
        # else 3 if any best reading was incomplete
        statuses = set()
        for line in sys.stdin:
            text = line.rstrip("\n")
            if not text.strip():
                continue
            statuses.add(_show(parser, text, args, json_lines=True))
        return 1 if 1 in statuses else max(statuses, default=0)
    return _show(parser, " ".join(args.text), args, json_lines=False)


def _show(parser: SemanticParser, text: str, args: argparse.Namespace, json_lines: bool) -> int:
    import json
    import sys

    result = parser.parse_chart(text, k=args.k)
    best = result.parses[0] if result.parses else None
    status = 1 if best is None else 0 if best.complete else INCOMPLETE_STATUS
    if args.json:
        data = {"text": text, "tokens": list(result.tokens),
                "complete": best is not None and best.complete,
                "skipped_content": list(best.skipped_content) if best else [],
                "parses": [p.to_json_dict() for p in result.parses]}
        print(json.dumps(data, ensure_ascii=False) if json_lines else
              json.dumps(data, indent=2, ensure_ascii=False))
        return status
    if best is None:
        print(f"no parse for {text!r}", file=sys.stderr)
        return 1
    if json_lines:
        print(f"# {text}")
    if not best.complete:
        print(f"incomplete: the best reading skipped the content "
              f"word{'s' if len(best.skipped_content) > 1 else ''} "
              f"{', '.join(repr(w) for w in best.skipped_content)}", file=sys.stderr)
    for rank, p in enumerate(result.parses, 1):
        print(f"{rank}. {p.lf_text}")
        print(f"   category {p.category}, act {p.act}, score {p.score:.3f}, "
              f"{'complete' if p.complete else 'incomplete'}")
        if p.skipped:
            print(f"   skipped: {' '.join(p.skipped)}")
        if p.skipped_content:
            print(f"   skipped content words: {' '.join(p.skipped_content)}")
        if not args.no_derivation:
            for line in p.derivation.lines("     "):
                print(line)
    return status
