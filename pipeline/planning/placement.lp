% Placement mode: the action theory where every put-down says where the object goes
% (docs/planning.md, "Placement mode"). Beside theory.lp (the paper's mode), not instead.
%
% Input facts (the driver adds them as symbols through clingo's backend, never as text;
% they come from pipeline/planning/placement.py, which also feeds the greedy baseline
% and the PDDL writer, so every planner solves the same problem):
%   obj(X).  target(X).  goal(hold). | goal(give).
%   returns(X).     with restore: X must be back at home(X) at the end
%   fits(X,L).      X may be put down at location L (home(X), cell(I,J), on(Y))
%   reach(L).       an object at L is within the arm's reach (it can be grasped there)
%   blocks(A,B).    an object at A blocks an object at B (in front of it, or on it)
%   conflict(L,M).  L and M overlap: not both occupied
%   support(L,Y).   L is usable only while Y stands at home(Y) (a top, or a home on Y)
%   travel(L,C).    the arm's travel to grasp or put down at L, millimetres
%   earliest(X,E).  X may move (the movable objects), not before step E+1: E is the
%                   number of its initial transitive blockers, each grasped before it
%
% Time: one *move* per step k (from state k-1 to state k): move(X,L,k) grasps X where it
% is and puts it down at L; fetch(X,k) grasps the target X and hands it over (goal give)
% or keeps it (goal hold: the last step). A move is two of the robot's actions
% (grasp, putdown), so the first satisfiable horizon has the fewest actions; at it, the
% #minimize statements give the shortest arm travel.

#program base.
#defined obj/1.  #defined target/1.  #defined goal/1.  #defined returns/1.
#defined fits/2. #defined reach/1.   #defined blocks/2. #defined conflict/2.
#defined support/2.  #defined travel/2.  #defined earliest/2.

at(X,home(X),0) :- obj(X).
ontable(X,0) :- at(X,_,0).
occ(L,0) :- at(_,L,0).
blockedloc(B,0) :- blocks(A,B), occ(A,0).

#program step(k).
1 { move(X,L,k) : fits(X,L), earliest(X,E), E < k ;
    fetch(X,k) : target(X), earliest(X,E), E < k } 1.
grasped(X,k) :- move(X,_,k).
grasped(X,k) :- fetch(X,k).

% Grasp: X is on the table, within reach, and nothing stands in front of it or on it.
:- grasped(X,k), not ontable(X,k-1).
:- grasped(X,k), at(X,A,k-1), not reach(A).
:- grasped(X,k), at(X,A,k-1), blockedloc(A,k-1).
% Put-down: somewhere else, free, overlapping no occupied place (X's own former place
% aside), on a support that stands at its home.
:- move(X,L,k), at(X,L,k-1).
:- move(X,L,k), occ(L,k-1).
:- move(X,L,k), conflict(L,M), occ(M,k-1), not at(X,M,k-1).
:- move(X,L,k), support(L,Y), not at(Y,home(Y),k-1).
% Holding the target ends the plan.
:- goal(hold), fetch(_,k-1).

% Effects and inertia.
at(X,L,k) :- move(X,L,k).
at(X,L,k) :- at(X,L,k-1), not grasped(X,k).
ontable(X,k) :- at(X,_,k).
occ(L,k) :- at(_,L,k).
blockedloc(B,k) :- blocks(A,B), occ(A,k).
given(X,k) :- fetch(X,k).
given(X,k) :- given(X,k-1).

% Cost (lexicographic after the fewest moves): the arm's travel to every grasp and
% every put-down.
#minimize { C@1,k,put : move(X,L,k), travel(L,C) }.
#minimize { C@1,k,grasp : grasped(X,k), at(X,A,k-1), travel(A,C) }.

% Search control (sound, it keeps an optimal plan; PlannerConfig(search_control=False)
% drops it). No object is moved twice in a row (the two moves merge into one, or
% cancel). Two consecutive moves that could be swapped, giving the same state, cost and
% validity, come in increasing object order: the swap is impossible exactly when the
% first one's source blocks the second's, the second's destination is, overlaps or
% blocks the first one's source, a destination stands on the other object, or the
% second is the final take of goal hold (dep(k), a superset of those cases).
#program control(k).
src(S,k) :- grasped(X,k), at(X,S,k-1).
dst(L,k) :- move(_,L,k).
:- grasped(X,k-1), grasped(X,k).
dep(k) :- src(A,k-1), src(B,k), blocks(A,B).
dep(k) :- src(A,k-1), dst(A,k).
dep(k) :- src(A,k-1), dst(L,k), conflict(L,A).
dep(k) :- src(A,k-1), dst(L,k), blocks(L,A).
dep(k) :- dst(L,k-1), support(L,Y), grasped(Y,k).
dep(k) :- dst(L,k), support(L,X), grasped(X,k-1).
dep(k) :- goal(hold), fetch(_,k).
:- grasped(X,k-1), grasped(Y,k), Y < X, not dep(k).

#program step(k).
#show move/3.
#show fetch/2.

#program check(k).
#external query(k).
:- query(k), target(X), goal(give), not given(X,k).
:- query(k), target(X), goal(hold), not fetch(X,k).
:- query(k), returns(X), not at(X,home(X),k).
