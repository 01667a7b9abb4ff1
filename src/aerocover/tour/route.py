"""Which parcels each battery flies, in which order and through which corners: a vehicle routing problem.

The framing
-----------
Flying many small parcels from one base is a *vehicle routing problem with
service times* and a route duration limit (Toth and Vigo, *Vehicle Routing:
Problems, Methods, and Applications*, 2nd ed., SIAM 2014, ch. 1): the base
is the depot, each battery a vehicle, each parcel a customer whose service
is its coverage flight, and the battery's usable minutes the limit on a
route's duration (transit, coverage, and the climb and descent once per
route). What is not standard is that the service depends on how the
customer is entered and left; each way is a client of its own, and a
parcel's clients form a *mutually exclusive, required client group*: a
solution visits exactly one of them (the generalised VRP, Ghiani and
Improta, EJOR 122, 2000, doi:10.1016/S0377-2217(99)00073-9). The edges carry
the transit time from one client's exit to the next one's entry, round
the no-fly zones; a parcel's mission items are a load against the
autopilot's store, so that no sortie holds more than it stores, and where
a ground station's file holds only so many waypoints (Litchi's), its
waypoints a second load.

The objective is the fewest sorties first, then the least flight time: each
vehicle has a fixed cost larger than any flight time a solution can save,
and a unit of duration costs one. The last piece of a parcel larger than a
battery carries, as a cost on the edges into it (not a duration), the time
of the whole batteries its cut needs, so that the choice of its route counts
them too.

The solver
----------
PyVRP (Wouda, Lan and Kool, *PyVRP: a high-performance VRP solver package*,
INFORMS Journal on Computing 36(4), 2024, doi:10.1287/ijoc.2023.0055), whose
iterated local search handles client groups, durations and loads. It is
given the solution that flies every parcel alone (feasible by construction)
and stopped after a number of iterations, so that the same seed gives the
same tour on any machine; a wall-clock limit is there for who asks for it.
PyVRP takes whole numbers: times are in deciseconds, rounded up, and the
limit rounded down.

Besides the solver: :func:`nearest_neighbour` (the parcels taken in
nearest-neighbour order, packed greedily into batteries) and
:func:`lower_bound`, for the benchmark.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import shapely

from ..errors import InputError
from ..mission.detour import MARGIN_M
from .services import Service, Setup, transit

__all__ = ["TourModel", "Routing", "build_model", "check_routes", "solve_model", "nearest_neighbour", "lower_bound"]

#: Whole units of a second PyVRP's integers count.
UNITS_PER_S = 10

#: Iterations of PyVRP's search without a better solution after which it stops, by default.
ITERATIONS = 3000


@dataclass(frozen=True, eq=False)
class TourModel:
    """The routing problem in PyVRP's terms: node 0 is the base, node ``k + 1`` option ``k``.

    Attributes
    ----------
    options : tuple of (service index, option index)
        What each client is.
    groups : tuple of tuple of int
        The clients (0-based) of each service: exactly one of each is flown.
    service : (n,) int array
        Each client's coverage time, in :data:`UNITS_PER_S`.
    cost : (n,) int array
        The whole batteries flown before a last piece, in the same units: a cost, not a duration.
    items : (n,) int array
        Mission items each client takes.
    duration : (n + 1, n + 1) int array
        Transit from a node's exit to another's entry; from the base it includes the climb and the descent
        of the sortie. ``-1`` between two clients of one group (never flown).
    limit : int
        The longest a sortie may last.
    capacity : int
        The mission items a sortie's waypoints may take.
    vertical : int
        The climb and descent of a sortie, counted on the edges from the base.
    waypoints : (n,) int array, optional
        Waypoints each client takes, where a sortie may hold at most ``waypoint_capacity`` (``None``: no limit).
    """

    options: tuple[tuple[int, int], ...]
    groups: tuple[tuple[int, ...], ...]
    service: np.ndarray
    cost: np.ndarray
    items: np.ndarray
    duration: np.ndarray
    limit: int
    capacity: int
    vertical: int = 0
    waypoints: np.ndarray | None = None
    waypoint_capacity: int | None = None

    @property
    def n(self) -> int:
        return len(self.options)

    def loads(self, clients) -> list[int]:
        """What a route of ``clients`` loads: its items, and its waypoints where they are limited."""
        c = list(clients)
        out = [int(self.items[c].sum())]
        if self.waypoints is not None:
            out.append(int(self.waypoints[c].sum()))
        return out

    def capacities(self) -> list[int]:
        return [int(self.capacity)] + ([int(self.waypoint_capacity)] if self.waypoints is not None else [])

    def fits(self, clients) -> bool:
        """Whether a route of ``clients`` keeps every load within its capacity."""
        return all(a <= b for a, b in zip(self.loads(clients), self.capacities()))

    def route_units(self, clients: list[int]) -> int:
        """A route's duration in the model's units (service and transit)."""
        nodes = [0, *(c + 1 for c in clients), 0]
        return int(sum(self.duration[a, b] for a, b in zip(nodes, nodes[1:])) + self.service[clients].sum())

    def route_cost(self, clients: list[int]) -> int:
        return self.route_units(clients) + int(self.cost[clients].sum())

    def alone(self) -> list[list[int]]:
        """Every service alone on a route, through its option of the shortest such route."""
        out = []
        for g in self.groups:
            out.append([min(g, key=lambda c: (self.route_cost([c]), c))])
        return out


@dataclass(frozen=True, eq=False)
class Routing:
    """What the router found: routes of clients (0-based), and how.

    ``status``: ``"pyvrp"`` (PyVRP's best, feasible), ``"alone"`` (one
    service per route: nothing better found, or nothing to combine).
    ``time_limit_bound``: whether a time limit ended the search before its
    iterations did (only then may the tour depend on the machine).
    """

    routes: tuple[tuple[int, ...], ...]
    cost: int
    runtime_s: float
    iterations: int
    status: str
    seed: int
    time_limit_bound: bool = False


def build_model(services: list[Service], setup: Setup, zones=(), *, limit_s: float | None = None,
                capacity: int | None = None, waypoint_capacity: int | None = None) -> TourModel:
    """The :class:`TourModel` of the services, the transits round ``zones`` (metres).

    ``limit_s``, ``capacity`` and ``waypoint_capacity``: tighter limits than
    the setup's, where a sortie came out over them.
    """
    t = setup.timing
    zones = list(zones)
    base = setup.base.xy
    opts = [(s, k) for s, svc in enumerate(services) for k in range(len(svc.options))]
    n = len(opts)
    entry = np.vstack([base] + [services[s].options[k].entry for s, k in opts])
    exit_ = np.vstack([base] + [services[s].options[k].exit for s, k in opts])
    group_of = np.array([-1] + [s for s, _ in opts])
    held = int(setup.held)
    extra_items = 2 * (1 + held) * int(t.split)  # the waypoints above a parcel's entry and exit
    service = np.array([_units(t.piece(services[s].options[k].waypoints.xy)) for s, k in opts], dtype=np.int64)
    cost = np.array([_units(services[s].options[k].fixed_s) for s, k in opts], dtype=np.int64)
    items = np.array([services[s].options[k].items + extra_items for s, k in opts], dtype=np.int64)
    duration = np.full((n + 1, n + 1), -1, dtype=np.int64)
    np.fill_diagonal(duration, 0)
    # the legs that would cross a no-fly zone are flown round it; the others straight
    legs = [(a, b) for a in range(n + 1) for b in range(n + 1) if a != b and (group_of[a] != group_of[b] or a == 0)]
    touched = np.zeros(len(legs), dtype=bool)
    if zones and legs:
        grown = shapely.union_all(zones).buffer(MARGIN_M, join_style="mitre")
        shapely.prepare(grown)
        ends = np.stack([exit_[[a for a, _ in legs]], entry[[b for _, b in legs]]], axis=1)
        touched = shapely.intersects(grown, shapely.linestrings(ends))
    for (a, b), around in zip(legs, touched):
        p, q = exit_[a], entry[b]
        pts = transit(p, q, zones) if around else np.vstack([p, q])
        if a == 0:
            secs = t.vertical() + t.seconds(pts) + (t.change() if b else 0.0)
        elif b == 0:
            secs = t.piece(pts)
        else:
            secs = t.piece(pts) + t.change()
        duration[a, b] = _units(secs)
    groups = tuple(tuple(c for c, (s, _) in enumerate(opts) if s == g) for g in range(len(services)))
    limit = int(math.floor((setup.usable_s if limit_s is None else limit_s) * UNITS_PER_S))
    waypoints = wcap = None
    if setup.max_waypoints is not None:  # the waypoints above a parcel's entry and exit too
        waypoints = np.array([len(services[s].options[k].waypoints) + 2 * int(t.split) for s, k in opts], dtype=np.int64)
        wcap = setup.max_waypoints if waypoint_capacity is None else int(waypoint_capacity)
    return TourModel(tuple(opts), groups, service, cost, items, duration, limit,
                     setup.capacity if capacity is None else int(capacity), int(math.floor(t.vertical() * UNITS_PER_S)),
                     waypoints, wcap)


def _units(seconds: float) -> int:
    return int(math.ceil(seconds * UNITS_PER_S - 1e-9))


def solve_model(model: TourModel, *, seed: int = 0, iterations: int = ITERATIONS,
                time_limit_s: float | None = None) -> Routing:
    """The fewest routes within the limits, then the least time: PyVRP's iterated local search.

    Stops after ``iterations`` iterations without improvement, a count of
    the search's own steps, so that the same seed gives the same result on
    an idle or a busy machine; ``time_limit_s``, where given, caps the
    wall clock too (``Routing.time_limit_bound`` says whether it ended the
    search). A model of one service needs no search.
    """
    t0 = time.perf_counter()
    start = model.alone()
    if len(model.groups) == 1:
        return Routing(tuple(tuple(r) for r in start), sum(model.route_cost(r) for r in start), 0.0, 0, "alone", seed)
    import pyvrp
    from pyvrp import stop as stops

    m = pyvrp.Model()
    depot = m.add_depot(m.add_location(0.0, 0.0, name="base"))
    worst = sum(model.route_cost(r) for r in start)
    m.add_vehicle_type(num_available=len(model.groups), capacity=model.capacities(), start_depot=depot, end_depot=depot,
                       fixed_cost=int(worst + 1), shift_duration=model.limit, unit_distance_cost=1,
                       unit_duration_cost=1, name="battery")
    groups = [m.add_client_group(required=True, name=f"parcel {g}") for g in range(len(model.groups))]
    locations = [m.locations[0]]
    for c, (s, k) in enumerate(model.options):
        loc = m.add_location(float(c), 0.0, name=f"option {s}.{k}")
        m.add_client(loc, delivery=model.loads([c]), service_duration=int(model.service[c]), required=False,
                     group=groups[s], name=f"parcel {s} option {k}")
        locations.append(loc)
    d = model.duration
    for a in range(model.n + 1):
        for b in range(model.n + 1):
            if a != b and d[a, b] >= 0:
                m.add_edge(locations[a], locations[b], distance=int(model.cost[b - 1]) if b else 0, duration=int(d[a, b]))
    data = m.data()
    initial = pyvrp.Solution(data, [list(r) for r in start])
    criteria = [stops.NoImprovement(int(iterations))]
    if time_limit_s is not None:
        criteria.append(stops.MaxRuntime(float(time_limit_s)))
    stop = criteria[0] if len(criteria) == 1 else stops.MultipleCriteria(criteria)
    result = m.solve(stop, seed=int(seed), display=False, initial_solution=initial, collect_stats=False)
    best = result.best
    if not best.is_feasible() or not best.is_complete():
        routes, status = start, "alone"
    else:
        routes = [[a.idx for a in r.schedule() if a.is_client()] for r in best.routes()]
        status = "pyvrp"
    routes = [r for r in routes if r]
    cost = sum(model.route_cost(r) for r in routes) + len(routes) * int(worst + 1)
    if status == "pyvrp" and (len(routes), cost) >= (len(start), sum(model.route_cost(r) for r in start) + len(start) * int(worst + 1)):
        routes, status = start, "alone"
        cost = sum(model.route_cost(r) for r in routes) + len(routes) * int(worst + 1)
    bound = time_limit_s is not None and float(result.runtime) >= float(time_limit_s)
    return Routing(tuple(tuple(int(c) for c in r) for r in routes), int(cost), time.perf_counter() - t0,
                   int(result.num_iterations), status, int(seed), bool(bound))


def check_routes(model: TourModel, routes) -> None:
    """Raise unless every group is flown once and every route keeps the model's limits."""
    flown = sorted(c for r in routes for c in r)
    groups = sorted(model.options[c][0] for c in flown)
    if groups != list(range(len(model.groups))):
        raise InputError("the router's tour does not fly every parcel exactly once")  # pragma: no cover
    for r in routes:
        if model.route_units(list(r)) > model.limit or not model.fits(r):
            raise InputError("the router's tour holds a sortie over the battery or the items")  # pragma: no cover


def nearest_neighbour(model: TourModel) -> list[list[int]]:
    """A baseline: from the base, always on to the nearest parcel not yet flown, a new battery when it would not fit.

    "Nearest" is the transit time to the closest entry of a parcel, whose
    option there is flown; a battery returns to the base when the next
    parcel (and the way back) would take it over its limit, its items or its waypoints.
    """
    left = set(range(len(model.groups)))
    routes: list[list[int]] = []
    while left:
        route: list[int] = []
        at, used = 0, 0
        while True:
            best = None
            for g in sorted(left):
                for c in model.groups[g]:
                    d = model.duration[at, c + 1]
                    if d < 0:
                        continue
                    key = (int(d), c)
                    if best is None or key < best[0]:
                        best = (key, g, c)
            if best is None:
                break
            _, g, c = best
            need = used + model.duration[at, c + 1] + model.service[c] + model.duration[c + 1, 0]
            if need <= model.limit and model.fits([*route, c]):
                route.append(c)
                used += int(model.duration[at, c + 1] + model.service[c])
                at = c + 1
                left.discard(g)
                continue
            if not route:  # nearest option alone does not fit: the group's best option alone does
                c = min(model.groups[g], key=lambda x: (model.route_cost([x]), x))
                route.append(c)
                left.discard(g)
            break
        routes.append(route)
    return routes


def lower_bound(model: TourModel) -> tuple[int, float]:
    """Fewest batteries and least total time (seconds) any tour of the model can have.

    Every service is entered once and left once: half of its cheapest edge
    in and half of its cheapest edge out (the climb and descent left off)
    plus its service, over its cheapest option, is a lower bound of its
    share of the tour's time; every sortie also climbs and descends once.
    Batteries: at least the total time over the limit, rounded up.
    """
    d = model.duration.astype(float)
    n = model.n
    inner = np.where(d >= 0, d, np.inf)
    np.fill_diagonal(inner, np.inf)
    vertical = float(model.vertical)
    inner[0, 1:] -= vertical  # counted once per battery below
    share = np.zeros(n)
    for c in range(n):
        into = inner[:, c + 1].min()
        out = inner[c + 1, :].min()
        share[c] = model.service[c] + model.cost[c] + 0.5 * (into + out)
    work = sum(min(share[c] for c in g) for g in model.groups)
    batteries = max(1, math.ceil((work + vertical) / model.limit)) if n else 0
    for _ in range(3):  # each battery climbs and descends once
        batteries = max(batteries, math.ceil((work + batteries * vertical) / model.limit))
    return batteries, (work + batteries * vertical) / UNITS_PER_S
