"""The user's dialogue act: what a sentence does, read off its root CCG category."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["UserAct", "act_of"]


class UserAct(StrEnum):
    """What the user's sentence does (the parser's :attr:`Parse.act`).

    The values are the strings of the dataset format (``kejia.weg/1``'s ``act`` field)
    and of every ``--json`` output.
    """

    REQUEST = "request"  # "I want the drink", "the porridge, please": asks for an object
    INFORM = "inform"  # "The food is below a box": constrains the object under discussion
    QUERY = "query"  # "Which drink is left of a food?": asks about the table
    COUNT = "count"  # "How many drinks are behind the can?": asks for a number
    YESNO = "yesno"  # "Is there a food under a box?": asks whether there is one


def act_of(category: str) -> UserAct:
    """The dialogue act of a root category: ``S[q]`` a query, ``S[count]`` a counting
    question, ``S[yn]`` a yes/no question, ``S[dcl]`` and ``PP`` an inform, anything else
    (``NP``, ``N``, ``S[req]``) a request."""
    if category.startswith("S[q]"):
        return UserAct.QUERY
    if category.startswith("S[count]"):
        return UserAct.COUNT
    if category.startswith("S[yn]"):
        return UserAct.YESNO
    if category.startswith("S[dcl]") or category == "PP":
        return UserAct.INFORM
    return UserAct.REQUEST
