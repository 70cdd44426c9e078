"""``kejia ground --kb KB.json TEXT``: the objects a sentence (or a logical form) refers to."""

from __future__ import annotations

import argparse

from kejia.commands._inputs import load_kb, load_parser

NAME = "ground"
HELP = ("ground a sentence or logical form in a knowledge base: the ids of its referents; "
        "exit status 1: no parse, 3: the reading skipped content words")

INCOMPLETE_STATUS = 3
"""Exit status when the reading is incomplete (it skipped a content word)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", nargs="+", metavar="TEXT",
                        help="the sentence (several arguments are joined by spaces)")
    parser.add_argument("--kb", required=True, metavar="KB.json",
                        help="knowledge base (kejia.kb/1 JSON)")
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (.json) or lexicon (.ccg); default: the seed lexicon")
    parser.add_argument("--lf", action="store_true",
                        help="TEXT is a logical form (e.g. 'lambda x. drink(x)'), not English")
    parser.add_argument("--json", action="store_true",
                        help="machine-readable output (see docs/language.md)")


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from pipeline.grounding import Grounder
    from pipeline.language import canonical, format_lf, parse_lf

    kb = load_kb(args.kb)
    text = " ".join(args.text)
    info: dict[str, object] = {"text": text}
    if args.lf:
        lf = canonical(parse_lf(text))
        info.update(lf=format_lf(lf), category=None, act=None, skipped=[], complete=True,
                    skipped_content=[])
    else:
        parser = load_parser(args.model)
        names = [o.name for o in kb.objects] + sorted(kb.categories)
        parses = parser.with_names(names).parse(text, k=1)
        if not parses:
            if args.json:
                print(json.dumps({**info, "lf": None, "complete": False, "skipped_content": [],
                                  "ids": [], "grounding": []}, indent=2, ensure_ascii=False))
            print(f"no parse for {text!r} (no reading spans the sentence)", file=sys.stderr)
            return 1
        best = parses[0]
        lf = best.lf
        info.update(lf=best.lf_text, category=best.category, act=best.act.value,
                    skipped=list(best.skipped), complete=best.complete,
                    skipped_content=list(best.skipped_content))
    result = Grounder(kb).evaluate(lf)
    ids = sorted(result.ids)
    objects = [{"id": i, "name": kb.object(i).name} for i in ids]
    status = 0 if info["complete"] else INCOMPLETE_STATUS
    if args.json:
        print(json.dumps({**info, "ids": ids, "grounding": objects, "decided": result.decided,
                          "certain": sorted(result.certain), "notes": list(result.notes)},
                         indent=2, ensure_ascii=False))
        return status
    print(f"logical form: {info['lf']}")
    if info.get("skipped"):
        print(f"skipped: {' '.join(info['skipped'])}")  # type: ignore[arg-type]
    content = [str(w) for w in info["skipped_content"]]  # type: ignore[attr-defined]
    if content:
        print(f"incomplete: the reading skipped the content word"
              f"{'s' if len(content) > 1 else ''} {', '.join(repr(w) for w in content)}: "
              "the grounding below is not what the sentence says")
    listing = ", ".join(f"{o['id']} {o['name']}" for o in objects)
    print(f"grounding: {{{listing}}}" if objects else "grounding: {} (no object fits)")
    if not result.decided:
        certain = ", ".join(f"{i} {kb.object(i).name}" for i in sorted(result.certain))
        print(f"undecided: {'; '.join(result.notes)}; certain: {{{certain}}}")
    return status
