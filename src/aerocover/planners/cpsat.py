"""The CP-SAT model of a coverage path, for the planners that solve it (OR-Tools CP-SAT).

The model (:func:`build_model`):

- one boolean per move ``u -> v`` between neighbouring cells, all in one
  ``AddCircuit`` constraint over the cells plus a dummy node, with the arcs
  ``landing -> dummy -> take-off`` fixed, so that every circuit is a
  Hamiltonian path from take-off to landing;
- the turn costs (:meth:`~aerocover.cost.CostModel.turn_weights`) in one of
  two forms (:func:`add_turns`), plus the move weights over the arcs
  (:meth:`~aerocover.cost.CostModel.move_weights`), scaled to integers and
  minimised.

Where every turn weighs the same (the ``turns`` objective) the turns are
*credits* (:func:`add_turn_credits`): a cell joined on both sides costs one
turn unless it goes straight on, and a straight passage is a literal that
may be on only with the move in and the move out along the same heading,
at most eight a cell. The objective is then a sum of unit literals, which
CP-SAT's core-guided search bounds well; it gets a core to itself, with the
feasibility-jump local search beside it (:func:`configure`). Measured with
a 7 s limit over three or four seeds: star-100 proven optimal (30) in 3.1 to
3.5 s (with the default portfolio of three workers 4.2 to 5.7 s; the
passage form below did not prove it in 7 s, 31 to 34 turns, and took
28 s); L-48 in 0.3 to 1.4 s, fr-vineyard-857 in 1.6 to 5.4 s, every other
shared area with a proven optimum in under 1 s; blocks-150 proven optimal
at 43 turns in 39 s with one seed of the default portfolio.

Otherwise (``weighted``, ``time``) the turns are *passages*
(:func:`add_passages`): at every cell one boolean per pair of neighbours
the path joins there (one neighbour at the take-off and landing cells),
exactly one per cell, as in the cycle-cover programme of
:func:`aerocover.bounds.cycle_cover_programme`; a passage uses the edge to a
neighbour exactly when one of the two arcs along that edge is used, and
costs the turn weight of its heading change. Its linear relaxation is the
cycle-cover relaxation, which proves these weighted objectives where the
credit form does not: measured with three workers and 7 s, holes-60
proven under ``weighted`` in 3.7 s (credits: 42 to 44 unproven) and under
``time`` in 4.4 to 4.9 s (credits: unproven). CP-SAT's portfolio needs
several workers for it; on two cores three prove the shared areas fastest
(two leave L-48 unproven, eight are slower on most).

The planners built on it: :mod:`aerocover.planners.exact` (the whole area),
:mod:`aerocover.planners.auto` (beside LNS), :mod:`aerocover.planners.improve`
(windows of a path, through :func:`circuit_with_turns`) and
:mod:`aerocover.planners.construct` (any path, where its sweeps fail).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ortools.sat.python import cp_model

from ..grid import move_codes
from ..problem import Problem

#: How many integer units one unit of objective is worth in the model.
SCALE = 1000

#: The reason given where CP-SAT proves the model infeasible.
INFEASIBLE_REASON = "CP-SAT proved that no path visits every cell once between take-off and landing"


@dataclass
class TurnLiterals:
    """The literals that cost a model's turns, as made by :func:`add_turns`.

    ``kind`` is ``"credits"`` (:func:`add_turn_credits`: entries are
    ``(cell, heading in, heading out, literal)``) or ``"passages"``
    (:func:`add_passages`: ``(cell, direction, direction or -1, literal)``).
    """

    kind: str
    items: list[tuple[int, int, int, cp_model.IntVar]]


@dataclass
class CoverageModel:
    """A CP-SAT model of a coverage path and the literals needed to read it."""

    model: cp_model.CpModel
    arcs: dict[tuple[int, int], cp_model.IntVar]  # (cell, direction) -> literal
    objective_scale: int
    turns: TurnLiterals


FREE = -2  #: a cell whose move in (or out) the model chooses
NO_HEADING = -1  #: a path end: no move in (or out) at all


def heading_change(a, b):
    """Heading change, in 45 degree steps (0 to 4), between direction codes ``a`` and ``b``."""
    k = abs(int(a) - int(b)) % 8
    return min(k, 8 - k)


def add_passages(
    model: cp_model.CpModel,
    neighbours: np.ndarray,
    arcs: dict[tuple[int, int], cp_model.IntVar],
    fixed_in: np.ndarray,
    fixed_out: np.ndarray,
    turn_w: np.ndarray,
) -> tuple[list, list[tuple[int, int, int, cp_model.IntVar]]]:
    """The passage literals of a circuit model and their turn costs.

    ``neighbours`` is the model's ``(m, 8)`` table of neighbour indices (-1:
    none), ``arcs`` its move literals keyed ``(cell, direction)``. A cell
    whose move in is fixed outside the model (``fixed_in`` a heading, or
    :data:`NO_HEADING` at the take-off) gets one passage per direction it
    may leave by, costing the turn from that heading; likewise for a fixed
    move out; a free cell gets one per pair of directions it may be joined
    by. Cells fixed on both sides get none. Each other cell takes exactly one
    passage, and a passage uses the edge towards a neighbour exactly when one
    of the two arcs along that edge is on.

    Returns the weighted objective terms and the passages.
    """
    m = len(neighbours)
    terms: list = []
    passages: list[tuple[int, int, int, cp_model.IntVar]] = []
    edge = {}
    for a in range(m):
        for d in range(8):
            b = int(neighbours[a, d])
            if b < 0:
                continue
            on = [x for x in (arcs.get((a, d)), arcs.get((b, (d + 4) % 8))) if x is not None]
            if on:
                edge[(a, d)] = on
    for a in range(m):
        if fixed_in[a] != FREE and fixed_out[a] != FREE:
            continue
        ports = [d for d in range(8) if (a, d) in edge]
        options: list[tuple[int, int, int]] = []  # (direction, direction or -1, weight)
        if fixed_in[a] == FREE and fixed_out[a] == FREE:
            for i, d1 in enumerate(ports):
                for d2 in ports[i + 1:]:
                    options.append((d1, d2, int(turn_w[4 - heading_change(d1, d2)])))
        elif fixed_out[a] == FREE:  # the move in is fixed: leave by d
            for d in ports:
                turn = 0 if fixed_in[a] == NO_HEADING else turn_w[heading_change(fixed_in[a], d)]
                options.append((d, -1, int(turn)))
        else:  # the move out is fixed: arrive from the neighbour at d, heading the other way
            for d in ports:
                turn = 0 if fixed_out[a] == NO_HEADING else turn_w[heading_change((d + 4) % 8, fixed_out[a])]
                options.append((d, -1, int(turn)))
        uses: dict[int, list] = {d: [] for d in ports}
        mine = []
        for d1, d2, w in options:
            x = model.NewBoolVar("")
            mine.append(x)
            passages.append((a, d1, d2, x))
            uses[d1].append(x)
            if d2 >= 0:
                uses[d2].append(x)
            if w:
                terms.append(w * x)
        model.AddExactlyOne(mine)
        for d in ports:
            model.Add(sum(uses[d]) == sum(edge[(a, d)]))
    return terms, passages


def add_turn_credits(
    model: cp_model.CpModel,
    neighbours: np.ndarray,
    arcs: dict[tuple[int, int], cp_model.IntVar],
    fixed_in: np.ndarray,
    fixed_out: np.ndarray,
    turn_w: np.ndarray,
) -> tuple[list, list[tuple[int, int, int, cp_model.IntVar]]]:
    """Turn costs of a circuit model as credits against the dearest turn.

    Each cell joined on both sides costs the largest weight of a heading
    change the grid allows (45 to 135 degrees) less a credit for every
    cheaper (move in, move out) pair it takes. A pair's literal may be on
    only with its move in and its move out; the pairs sharing a move are
    bounded together by that move's literal. Where one side is fixed
    (``fixed_in`` a heading, or a fixed move out), the other side's move
    literal is the pair's literal. Path ends cost nothing; cells fixed on
    both sides get nothing.

    Under ``turns`` only the straight pairs earn a credit, eight literals
    a cell at most, against the passages' 28, and the objective is a sum of
    unit-weight literals, which CP-SAT's core search bounds well.

    Returns the weighted objective terms (an integer constant among them)
    and the credit pairs ``(cell, heading in, heading out, literal)``.
    """
    m = len(neighbours)
    terms: list = []
    pairs: list[tuple[int, int, int, cp_model.IntVar]] = []
    dearest = int(max(turn_w[1:4]))
    credit = dearest - turn_w
    for c in range(m):
        if fixed_in[c] == NO_HEADING or fixed_out[c] == NO_HEADING:
            continue
        if fixed_in[c] != FREE and fixed_out[c] != FREE:
            continue
        if fixed_in[c] != FREE:
            ins = {int(fixed_in[c]): None}
        else:
            ins = {}
            for d in range(8):
                b = int(neighbours[c, (d + 4) % 8])
                if b >= 0 and (b, d) in arcs:
                    ins[d] = arcs[(b, d)]
        if fixed_out[c] != FREE:
            outs = {int(fixed_out[c]): None}
        else:
            outs = {d: arcs[(c, d)] for d in range(8) if (c, d) in arcs}
        if not ins or not outs:
            continue
        terms.append(dearest)
        by_in: dict[int, list] = {d: [] for d in ins}
        by_out: dict[int, list] = {d: [] for d in outs}
        for di, xi in ins.items():
            for do, xo in outs.items():
                k = heading_change(di, do)
                if k == 4 or credit[k] <= 0:
                    continue
                if xi is None or xo is None:
                    x = xo if xi is None else xi
                else:
                    x = model.NewBoolVar("")
                    by_in[di].append(x)
                    by_out[do].append(x)
                pairs.append((c, di, do, x))
                terms.append(-int(credit[k]) * x)
        for d, xs in by_in.items():
            if xs:
                model.Add(sum(xs) <= ins[d])
        for d, xs in by_out.items():
            if xs:
                model.Add(sum(xs) <= outs[d])
    return terms, pairs


def add_turns(
    model: cp_model.CpModel,
    neighbours: np.ndarray,
    arcs: dict[tuple[int, int], cp_model.IntVar],
    fixed_in: np.ndarray,
    fixed_out: np.ndarray,
    turn_w: np.ndarray,
) -> tuple[list, TurnLiterals]:
    """The turn costs of a circuit model, in the form that solves it fastest.

    Where every turn weighs the same (``turns``) that is
    :func:`add_turn_credits`, otherwise :func:`add_passages`; the module
    docstring gives the measurements. Returns the objective terms and the
    literals (for :func:`hint_path`).
    """
    if len({int(w) for w in turn_w[1:4]}) == 1:
        terms, items = add_turn_credits(model, neighbours, arcs, fixed_in, fixed_out, turn_w)
        return terms, TurnLiterals("credits", items)
    terms, items = add_passages(model, neighbours, arcs, fixed_in, fixed_out, turn_w)
    return terms, TurnLiterals("passages", items)


def circuit_with_turns(
    model: cp_model.CpModel,
    neighbours: np.ndarray,
    fixed_in: np.ndarray,
    fixed_out: np.ndarray,
    links: list[tuple[int, int]],
    turn_w: np.ndarray,
    move_w: np.ndarray,
) -> tuple[dict[tuple[int, int], cp_model.IntVar], list, TurnLiterals]:
    """Move literals in one ``AddCircuit``, with their turn costs (:func:`add_turns`).

    There is a move from every cell whose move out is :data:`FREE` to every
    neighbour whose move in is; each ``(exit, entry)`` of ``links`` is closed
    through a dummy node of its own, fixed on. Returns the move literals keyed
    ``(cell, direction)``, the weighted objective terms (moves and turns) and
    the turn literals.
    """
    m = len(neighbours)
    arcs: dict[tuple[int, int], cp_model.IntVar] = {}
    circuit = []
    terms: list = []
    for a in range(m):
        if fixed_out[a] != FREE:
            continue
        for d in range(8):
            b = int(neighbours[a, d])
            if b < 0 or fixed_in[b] != FREE:
                continue
            x = model.NewBoolVar("")
            arcs[(a, d)] = x
            circuit.append((a, b, x))
            if move_w[d]:
                terms.append(int(move_w[d]) * x)
    one = model.NewConstant(1)
    for j, (exit_, entry) in enumerate(links):
        circuit.append((int(exit_), m + j, one))
        circuit.append((m + j, int(entry), one))
    model.AddCircuit(circuit)
    turns, literals = add_turns(model, neighbours, arcs, fixed_in, fixed_out, turn_w)
    return arcs, terms + turns, literals


def hint_path(model: cp_model.CpModel, neighbours: np.ndarray, arcs, turns: TurnLiterals,
              moves: set[tuple[int, int]]) -> None:
    """Hint the moves ``(cell, direction)`` of a known path and the turn literals they set."""
    for key, x in arcs.items():
        model.AddHint(x, key in moves)
    if turns.kind == "credits":
        ins = {(int(neighbours[a, d]), d) for a, d in moves}  # (cell, heading in)
        own = {x.Index() for x in arcs.values()}
        for a, di, do, x in turns.items:
            if x.Index() not in own:  # pairs next to a fixed move are move literals, hinted above
                model.AddHint(x, (a, di) in ins and (a, do) in moves)
        return
    ends = moves | {(int(neighbours[a, d]), (d + 4) % 8) for a, d in moves}
    for a, d1, d2, x in turns.items:
        model.AddHint(x, (a, d1) in ends and (d2 < 0 or (a, d2) in ends))


def build_model(problem: Problem) -> CoverageModel:
    """The circuit model of a problem, as the module docstring describes it."""
    grid = problem.grid
    n = grid.n
    nb = grid.neighbours
    start, end = problem.start, problem.end
    turn_w = np.rint(problem.cost.turn_weights() * SCALE).astype(np.int64)
    move_w = np.rint(problem.cost.move_weights() * SCALE).astype(np.int64)

    m = cp_model.CpModel()
    fixed_in = np.full(n, FREE)
    fixed_out = np.full(n, FREE)
    fixed_in[start] = NO_HEADING
    fixed_out[end] = NO_HEADING
    arcs, terms, turns = circuit_with_turns(m, nb, fixed_in, fixed_out, [(end, start)], turn_w, move_w)
    m.Minimize(sum(terms))
    return CoverageModel(model=m, arcs=arcs, objective_scale=SCALE, turns=turns)


def configure(solver: cp_model.CpSolver, cm: CoverageModel, workers: int, core_search: bool = True) -> bool:
    """Set CP-SAT's portfolio for a coverage model.

    On the credit form the objective is a sum of unit literals, and the
    core-guided search proves it fastest when it has a core to itself, with
    only CP-SAT's feasibility-jump local search beside it (two workers; the
    module docstring gives the measurements). The passage form is proven by
    the linear relaxation, so it gets ``workers`` workers of the default
    portfolio. Returns whether the core search was chosen.
    """
    if core_search and cm.turns.kind == "credits":
        solver.parameters.num_workers = 2
        solver.parameters.subsolvers.append("core")
        solver.parameters.use_lns = False
        return True
    solver.parameters.num_workers = workers
    return False


def objective_bound(problem: Problem, cm: CoverageModel, solver: cp_model.CpSolver) -> float:
    """CP-SAT's proven bound in the objective's units: whole turns (at least 0), or J with the paper's K2.

    Under ``time`` it bounds the surrogate only.
    """
    bound = solver.BestObjectiveBound() / cm.objective_scale
    if problem.cost.objective == "weighted":
        return bound + problem.cost.k2  # the model leaves out the constant K2
    if problem.cost.objective == "turns":
        return max(0.0, float(math.ceil(bound - 1e-6)))
    return bound


def read_path(problem: Problem, cm: CoverageModel, solver: cp_model.CpSolver) -> np.ndarray:
    """The path from a solved model, take-off to landing."""
    nb = problem.grid.neighbours
    succ = np.full(problem.n, -1, dtype=np.int64)
    for (u, d), x in cm.arcs.items():
        if solver.BooleanValue(x):
            succ[u] = nb[u, d]
    path = [problem.start]
    while path[-1] != problem.end and len(path) <= problem.n:
        path.append(int(succ[path[-1]]))
    return np.asarray(path, dtype=np.int64)


def add_hint(problem: Problem, cm: CoverageModel, path: np.ndarray) -> None:
    """Hint a known path to the solver."""
    codes = move_codes(problem.grid.cell_rc[path])
    on = set(zip(np.asarray(path[:-1]).tolist(), codes.tolist()))
    hint_path(cm.model, problem.grid.neighbours, cm.arcs, cm.turns, on)
