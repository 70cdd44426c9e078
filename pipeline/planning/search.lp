% Search control: redundant for correctness, it only makes solving fast and the plan
% choice deterministic. Without this file the planner returns plans of the same length
% (PlannerConfig(search_control=False); the tests check it).
%
% Input facts (from the driver): rank(X,R) with R = 0, 1, ... in increasing id order of
% the movable objects; levels(N) = number of movable objects; cap(C) = the horizon limit.

#program base.
#defined rank/2.  #defined levels/1.  #defined cap/1.

#program step(t).
% Dominance: an optimal plan never grasps an object other than the target that blocks
% nothing any more (in particular, never one it moved before). Such a grasp(X) removes no
% relation and must be followed by putdown(X) (only the target can be given), so the
% pair changes no fluent and dropping it gives a shorter valid plan.
:- occurs(grasp(X),t-1), not target(X),
   not h(behind(Z,X),t-1) : init(behind(Z,X));
   not h(above(X,Y),t-1) : init(above(X,Y)).

% Tie-break (with --heuristic=Domain): decide earlier steps first and, at each step, try
% the grasp of the lowest id first. Among independent removals the plan clears lower ids
% first; the order is fixed, so the same KB always gives the same plan.
#heuristic occurs(grasp(X),t-1) : rank(X,R), levels(N), cap(C). [(C-t+1)*(N+1) + (N-R), true]
