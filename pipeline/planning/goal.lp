% The goal, queried at one horizon at a time (iclingo's check part): the first horizon t
% whose query(t) is satisfiable gives a shortest plan.

#program check(t).
#external query(t).

reached(t) :- target(X), goal(hold), h(holding(X),t).
reached(t) :- target(X), goal(give), h(given(X),t).
:- query(t), not reached(t).
