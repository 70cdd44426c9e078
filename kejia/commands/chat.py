"""``kejia chat``: the dialogue manager on standard input, one user turn a line.

Each non-blank line of standard input is one turn (lines starting with ``#`` are
comments); each turn prints one reply line: the robot's reply text, or with ``--json``
one JSON object per line (JSON Lines, documented in ``docs/dialogue.md``).
"""

from __future__ import annotations

import argparse

from kejia.commands._inputs import load_kb, load_parser

NAME = "chat"
HELP = "talk to the dialogue manager over a knowledge base, one turn a line on stdin"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kb", required=True, metavar="KB.json",
                        help="knowledge base in the kejia.kb/1 JSON form "
                             "(e.g. recordings/table1_kb.json)")
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (kejia.parser/1 JSON) or lexicon (.ccg); "
                             "default: the seed lexicon")
    parser.add_argument("--json", action="store_true",
                        help="one JSON object per turn (JSON Lines) instead of the reply text")
    parser.add_argument("--list-up-to", type=int, default=0, metavar="N",
                        help="name the candidates when there are at most N of them "
                             "(default 0: never, as in the paper)")
    parser.add_argument("--min-confidence", type=float, default=0.0, metavar="C",
                        help="ask to repeat a turn whose confidence is below C; a line "
                             "'TEXT<TAB>CONFIDENCE' gives a turn its ASR confidence "
                             "(default 0: accept every turn)")
    parser.add_argument("--verbose", "-v", action="store_true",
                        help="also print each turn's logical form and candidates to stderr")


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from pipeline.dialogue import DialogueManager, ReplyTemplates

    kb = load_kb(args.kb)
    parser = load_parser(args.model)
    manager = DialogueManager(parser, kb, ReplyTemplates(list_up_to=args.list_up_to),
                              min_confidence=args.min_confidence)
    interactive = sys.stdin.isatty()
    out = sys.stdout
    while True:
        if interactive:
            print("you> ", end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line:
            break
        text = line.rstrip("\r\n")
        if not text.strip() or text.lstrip().startswith("#"):
            continue
        confidence = None
        head, tab, tail = text.rpartition("\t")
        if tab:
            try:
                confidence = float(tail)
                text = head
            except ValueError:
                pass
        reply = manager.turn(text, confidence)
        if args.json:
            out.write(json.dumps(reply.to_json_dict(kb), ensure_ascii=False) + "\n")
        else:
            out.write(("robot> " if interactive else "") + reply.text + "\n")
        out.flush()
        if args.verbose:
            names = ", ".join(f"{i} {kb.object(i).name}" for i in sorted(reply.candidates))
            print(f"  [{reply.user_act or '-'} -> {reply.act.value}] lf: {reply.lf_text or '-'}"
                  f"; candidates: {{{names}}}"
                  + (f"; goal: {reply.goal.object_id}" if reply.goal else "")
                  + (f"; goals: {', '.join(str(g.object_id) for g in reply.goals)}"
                     if len(reply.goals) > 1 else ""),
                  file=sys.stderr)
    return 0
