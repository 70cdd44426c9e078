% Search control: redundant for correctness, it only makes solving fast and the plan
% choice deterministic. Without this file the planner returns plans of the same length
% (PlannerConfig(search_control=False); the tests check it).
%
% Input facts (from the driver): rank(X,R) with R = 0, 1, ... in increasing id order of
% the movable objects; levels(N) = number of movable objects; cap(C) = the horizon limit.

#program base.
#defined rank/2.  #defined levels/1.  #defined cap/1.

% X blocks something initially.
blocker(X) :- init(behind(_,X)).
blocker(X) :- init(above(X,_)).

#program step(t).
% Dominance: an optimal plan never grasps an object other than the target that blocks
% nothing any more (in particular, never one it moved before). Such a grasp(X) removes no
% relation and must be followed by putdown(X) (only the target can be given), so the
% pair changes no fluent and dropping it gives a shorter valid plan.
%
% Every relation in which X is the blocker (behind(Z,X), above(X,Y)) holds from state 0
% until X is first grasped and never again (inertia; no action creates a relation), so
% they are all true or all false together: "X blocks nothing at t-1" is "X blocked
% nothing initially" or "one of X's initial relations has ended". Written this way the
% dominance is one plain constraint per initial relation and step, with no auxiliary
% atom and no conditional literal (the conditional form grounded about 3x slower).
:- occurs(grasp(X),t-1), not target(X), not blocker(X).
:- occurs(grasp(X),t-1), not target(X), init(behind(Z,X)), not h(behind(Z,X),t-1).
:- occurs(grasp(X),t-1), not target(X), init(above(X,Y)), not h(above(X,Y),t-1).

% Symmetry breaking (no rule here: the driver's earliest/2 facts, read by theory.lp's
% choice rules). Objects other than the target with the same blockers that block the
% same objects are interchangeable: renaming them in a plan gives a valid plan of the
% same length, and they never block each other in a solvable scene. So some shortest
% plan grasps each such class in increasing id order, and under search control the
% member with k lower-id class mates gets its earliest grasp 2 * k steps later (each
% mate is grasped and put down first). A wide scene's k blockers then ground about half
% the grasp candidates. PlannerConfig(search_control=False) drops the delay.

% Tie-break (with --heuristic=Domain): decide earlier steps first and, at each step, try
% the grasp of the lowest id first. Among independent removals the plan clears lower ids
% first; the order is fixed, so the same KB always gives the same plan.
#heuristic occurs(grasp(X),t-1) : rank(X,R), levels(N), cap(C). [(C-t+1)*(N+1) + (N-R), true]
