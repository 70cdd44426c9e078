"""``kejia parse TEXT``: ranked parses of a sentence with derivations and logical forms."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from kejia.commands._inputs import load_parser

if TYPE_CHECKING:
    from pipeline.language import SemanticParser

NAME = "parse"
HELP = "parse a sentence into ranked logical forms (CCG semantic parser)"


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
        # one sentence a line; JSON Lines with --json; status 1 if any line did not parse
        status = 0
        for line in sys.stdin:
            text = line.rstrip("\n")
            if not text.strip():
                continue
            status = max(status, _show(parser, text, args, json_lines=True))
        return status
    return _show(parser, " ".join(args.text), args, json_lines=False)


def _show(parser: SemanticParser, text: str, args: argparse.Namespace, json_lines: bool) -> int:
    import json
    import sys

    result = parser.parse_chart(text, k=args.k)
    if args.json:
        data = {"text": text, "tokens": list(result.tokens),
                "parses": [p.to_json_dict() for p in result.parses]}
        print(json.dumps(data, ensure_ascii=False) if json_lines else
              json.dumps(data, indent=2, ensure_ascii=False))
        return 0 if result.parses else 1
    if not result.parses:
        print(f"no parse for {text!r}", file=sys.stderr)
        return 1
    if json_lines:
        print(f"# {text}")
    for rank, p in enumerate(result.parses, 1):
        print(f"{rank}. {p.lf_text}")
        print(f"   category {p.category}, act {p.act}, score {p.score:.3f}")
        if p.skipped:
            print(f"   skipped: {' '.join(p.skipped)}")
        if not args.no_derivation:
            for line in p.derivation.lines("     "):
                print(line)
    return 0
