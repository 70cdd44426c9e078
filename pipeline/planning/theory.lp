% The action theory of KeJia's manipulation planner (the paper's Sect. 4, Pi).
%
% Input facts, added by the driver as symbols through clingo's backend (never as text):
%   object(X).          every object of the knowledge base (Gamma)
%   movable(X).         objects the robot may grasp (the target and its blockers)
%   earliest(X,E).      for each movable X: X is not grasped before step E (2 * its
%                       transitive blockers, see blockers.py; plus 2 * the number of
%                       lower ids interchangeable with X under search control, see
%                       search.lp; 0 everywhere is the plain theory)
%   target(X).          the grounded query (G)
%   goal(hold). | goal(give).
%   init(behind(X,Y)).  X is behind Y (Y is in front of X and blocks it)
%   init(above(X,Y)).   X stands on Y (and blocks it)
%   name(X,S). category(X,C).   the KB's labels, as strings (not used by the rules)
%
% Time: h(F,T) says fluent F holds in state T; occurs(A,T) is the action that leads from
% state T to state T+1 (the paper's grasp(6,0), putdown(6,1), ...).

#program base.
#defined object/1.   #defined movable/1.  #defined target/1.  #defined goal/1.
#defined init/1.     #defined name/2.     #defined category/2.  #defined earliest/2.

h(F,0) :- init(F).

#program step(t).
% One action between state t-1 and state t (the paper's plans are sequential).
%
% Hand invariant: the hand is empty in even states and full in odd ones. It starts
% empty, grasp needs it empty and fills it, putdown and give need it full and empty it,
% and every step has exactly one action. So grasps are only grounded at even steps and
% put-downs/hand-overs at odd steps: the same plans, half the ground program. (For the
% same reason the hand-empty precondition below grounds to nothing: no holding atom
% exists in an even state.)
%
% Earliest grasps: every transitive blocker of X is grasped and put down before X is
% grasped (two steps each: the blocking relation persists until the blocker is grasped,
% and a non-target object in the hand can only be put down), so no plan grasps X before
% step E = earliest(X,E), nor puts it down (or gives it) before step E+1. Candidates
% outside these windows are never grounded: the same plans, a smaller ground program
% (the target alone is a candidate at about 2 * blockers steps fewer).
1 { occurs(grasp(X),t-1) : movable(X), earliest(X,E), E <= t-1 } 1 :- (t-1) \ 2 = 0.
1 { occurs(putdown(X),t-1) : movable(X), earliest(X,E), E < t-1;
    occurs(give(X),t-1) : target(X), goal(give), earliest(X,E), E < t-1 } 1 :- (t-1) \ 2 = 1.

% Effects. grasp(X): the robot holds X; X no longer stands on anything (above(X,Y)
% ends) and no longer hides anything behind it (behind(Z,X) ends: inertia below).
% putdown(X) sets X down in free space, clear of every object: no relation starts.
% give(X) hands X over to the user.
h(holding(X),t) :- occurs(grasp(X),t-1).
h(given(X),t)   :- occurs(give(X),t-1).

% Preconditions of grasp(X) (the paper's three, plus: X is still on the table).
:- occurs(grasp(X),t-1), h(holding(Y),t-1).      % the hand is empty
:- occurs(grasp(X),t-1), h(above(Y,X),t-1).      % nothing is above X
:- occurs(grasp(X),t-1), h(behind(X,Y),t-1).     % nothing is in front of X
:- occurs(grasp(X),t-1), h(given(X),t-1).
% putdown(X) and give(X) need X in the hand.
:- occurs(putdown(X),t-1), not h(holding(X),t-1).
:- occurs(give(X),t-1), not h(holding(X),t-1).

% Inertia laws (the paper's): above(X,Y) persists unless grasp(X), behind(X,Y) unless
% grasp(Y); a hand-over is final. holding(X) needs no law: in an odd state the only
% possible action is putdown(X) or give(X), which ends it.
h(above(X,Y),t)  :- h(above(X,Y),t-1), not occurs(grasp(X),t-1).
h(behind(X,Y),t) :- h(behind(X,Y),t-1), not occurs(grasp(Y),t-1).
h(given(X),t)    :- h(given(X),t-1).

#show occurs/2.
