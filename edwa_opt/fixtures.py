"""Ready-made scenarios: the paper's two scenes, the classic DWA scene, seeded random scenes, and
the classic DWA program's population of scenes with two of them chosen as Scenes 1 and 2.

The paper gives no obstacle coordinates (its Figures 4(a) and 5(a) are not in the text), so
Scene 1 and Scene 2 are built from its description of them, as documented in each function:
by hand (:func:`paper_scene_1`, :func:`paper_scene_2`), and as the first scenes of the program's
random population that match the text (:func:`program_scene_1`, :func:`program_scene_2`).
Every fixture is a function returning a fresh :class:`~edwa_opt.scenario.Scenario`; the public
mapping :data:`FIXTURES` lists them by name for the command line and for tests.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .obstacles import BouncingObstacle, LinearObstacle, Obstacle, StaticObstacle
from .scenario import Scenario
from .validation import require_int, require_number, unknown_name

__all__ = ["paper_scene_1", "paper_scene_2", "classic", "random_scene", "PROGRAM_BOUNDS",
           "PROGRAM_SEED", "program_obstacles", "program_scene", "program_population",
           "route_thirds", "is_scene_1_like", "is_scene_2_like", "program_scene_1",
           "program_scene_2", "FIXTURES", "get_fixture"]

PAPER_BOUNDS = (0.0, 10.0, 0.0, 10.0)
PAPER_START = (0.0, 0.0, 0.1 * math.pi)
PAPER_GOAL = (10.0, 10.0)
PAPER_RADIUS = 0.5
# Steps the paper's runs need are 340-399 at dt = 0.1 s; the cap leaves room for detours.
PAPER_MAX_STEPS = 1500


def _static(points, radius=PAPER_RADIUS) -> list[Obstacle]:
    return [StaticObstacle(tuple(p), radius) for p in points]


def _moving(specs, bounds=PAPER_BOUNDS, radius=PAPER_RADIUS) -> list[Obstacle]:
    return [BouncingObstacle(tuple(c), tuple(v), radius, bounds) for c, v in specs]


def paper_scene_1() -> Scenario:
    """Scene 1 of the paper (Figure 4), rebuilt from the text.

    10 m × 10 m map, start (0, 0) at heading 0.1π with v = ω = 0, goal (10, 10), 20 obstacles
    of radius 0.5 m ("influence radius", including the robot, which is a point). The text says
    the obstacles are "denser near the half-way of travel" and that few lie near the goal;
    here 4 obstacles sit near the start, 12 in a band around the map's centre (distance along
    the start-goal diagonal 5.5-9.5 m of 14.1 m), 4 beyond it. Four of them move (the paper's
    purple circles): they bounce inside the map at 0.10-0.15 m/s, slow enough that a robot
    at v_max = 1 m/s can always out-manoeuvre them.
    """
    static = _static([
        (1.2, 2.2), (2.6, 1.0), (2.2, 3.4), (3.8, 2.4),           # near the start
        (4.0, 4.5), (5.0, 3.6), (4.6, 5.8), (5.9, 4.7),           # the dense middle band
        (3.3, 6.2), (6.4, 3.2), (5.7, 6.6), (6.9, 5.6),
        (8.2, 7.0), (7.2, 8.4),                                   # beyond the middle
        (9.0, 8.6), (8.4, 9.6),
    ])
    moving = _moving([
        ((5.2, 5.0), (0.10, -0.08)),
        ((3.6, 5.2), (0.0, 0.12)),
        ((6.6, 4.6), (-0.10, 0.05)),
        ((7.8, 7.9), (0.08, -0.10)),
    ])
    return Scenario(
        name="paper_scene_1", bounds=PAPER_BOUNDS, start=PAPER_START, goal=PAPER_GOAL,
        obstacles=static + moving, goal_tolerance=0.5, dt=0.1, max_steps=PAPER_MAX_STEPS,
        description=paper_scene_1.__doc__.split("\n\n")[1].strip())


def paper_scene_2() -> Scenario:
    """Scene 2 of the paper (Figure 5), rebuilt from the text.

    Same map, start and goal as Scene 1, with fewer obstacles (12): dense in the first half of
    the route ("two large fluctuations ... due to the dense obstacles" in the first ~40 % of the
    run), almost none in the middle, and one pair about 70 % of the way along (the "slight
    fluctuations" the paper sees near 230-250 of 340). Three of them move slowly.
    """
    static = _static([
        (1.0, 1.9), (2.3, 0.9), (2.0, 2.9), (3.2, 2.0),
        (3.0, 3.9), (4.2, 3.0), (3.9, 5.0), (5.1, 3.9),
        (7.6, 7.0),
    ])
    moving = _moving([
        ((1.6, 4.2), (0.12, -0.05)),
        ((4.6, 1.6), (-0.05, 0.12)),
        ((7.0, 8.2), (0.08, 0.0)),
    ])
    return Scenario(
        name="paper_scene_2", bounds=PAPER_BOUNDS, start=PAPER_START, goal=PAPER_GOAL,
        obstacles=static + moving, goal_tolerance=0.5, dt=0.1, max_steps=PAPER_MAX_STEPS,
        description=paper_scene_2.__doc__.split("\n\n")[1].strip())


def classic() -> Scenario:
    """The scene of the classic DWA sample program: start (0, 0) heading π/2, goal (10, 10),
    ten static obstacles of radius 0.5 m, robot as a point."""
    points = [(0, 2), (4, 2), (4, 4), (5, 4), (5, 5), (5, 6), (5, 9), (8, 8), (8, 9), (7, 9)]
    return Scenario(
        name="classic", bounds=(-1.0, 11.0, -1.0, 11.0), start=(0.0, 0.0, math.pi / 2),
        goal=(10.0, 10.0), obstacles=_static(points), goal_tolerance=0.5, dt=0.1,
        max_steps=1000, description="obstacles of the classic DWA sample program")


def random_scene(seed: int, n_static: int = 15, n_moving: int = 0, *,
                 bounds=PAPER_BOUNDS, start=PAPER_START, goal=PAPER_GOAL,
                 radius: float | tuple[float, float] = PAPER_RADIUS,
                 speed: tuple[float, float] = (0.05, 0.2), clear_radius: float = 1.5,
                 min_gap: float = 0.3, dt: float = 0.1, max_steps: int = PAPER_MAX_STEPS,
                 max_tries: int = 10_000) -> Scenario:
    """A seeded random scene, reproducible bit for bit for a given seed and arguments.

    Parameters
    ----------
    seed : int
        Seed of the :class:`numpy.random.Generator` that draws everything.
    n_static, n_moving : int
        Numbers of static and bouncing obstacles (≥ 0).
    bounds, start, goal
        Map extent ``(xmin, xmax, ymin, ymax)``, start pose ``(x, y, θ)``, goal ``(x, y)``.
    radius : float or (float, float)
        Obstacle radius, or a range to draw it from uniformly, m.
    speed : (float, float)
        Range of the moving obstacles' speeds, m/s; directions are uniform.
    clear_radius : float
        No obstacle's disc comes within this distance of the start or the goal at t = 0, m.
    min_gap : float
        Smallest gap between two obstacles' discs at t = 0, m (≥ 0), so that they do not merge.
    max_tries : int
        Candidate draws allowed before giving up (raises ValueError: the scene is too dense).
    """
    require_int("seed", seed, lo=0)
    require_int("n_static", n_static, lo=0)
    require_int("n_moving", n_moving, lo=0)
    require_number("clear_radius", clear_radius, lo=0.0)
    require_number("min_gap", min_gap, lo=0.0)
    r_lo, r_hi = (radius, radius) if np.isscalar(radius) else tuple(radius)
    require_number("radius", r_lo, lo=0.0, lo_open=True)
    require_number("radius (upper)", r_hi, lo=r_lo)
    s_lo, s_hi = speed
    require_number("speed (lower)", s_lo, lo=0.0)
    require_number("speed (upper)", s_hi, lo=s_lo)
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = (float(b) for b in bounds)
    keep_clear = np.array([start[:2], goal], dtype=float)
    centers: list[np.ndarray] = []
    radii: list[float] = []
    tries = 0
    total = n_static + n_moving
    while len(centers) < total:
        tries += 1
        if tries > max_tries:
            raise ValueError(f"could not place {total} obstacles in {max_tries} draws "
                             f"(placed {len(centers)}); lower the density or clear_radius")
        r = float(rng.uniform(r_lo, r_hi)) if r_hi > r_lo else float(r_lo)
        c = rng.uniform((xmin + r, ymin + r), (xmax - r, ymax - r))
        if np.min(np.hypot(*(keep_clear - c).T)) < clear_radius + r:
            continue
        if centers and np.min(np.hypot(*(np.array(centers) - c).T) - np.array(radii)) < r + min_gap:
            continue
        centers.append(c)
        radii.append(r)
    obstacles: list[Obstacle] = [StaticObstacle(tuple(c), r)
                                 for c, r in zip(centers[:n_static], radii[:n_static])]
    for c, r in zip(centers[n_static:], radii[n_static:]):
        heading = rng.uniform(-math.pi, math.pi)
        s = float(rng.uniform(s_lo, s_hi))
        obstacles.append(BouncingObstacle(tuple(c), (s * math.cos(heading), s * math.sin(heading)),
                                          r, (xmin, xmax, ymin, ymax)))
    return Scenario(name=f"random_s{seed}_n{n_static}_m{n_moving}", bounds=(xmin, xmax, ymin, ymax),
                    start=tuple(start), goal=tuple(goal), obstacles=obstacles, dt=dt,
                    max_steps=max_steps,
                    description=f"random_scene(seed={seed}, n_static={n_static}, n_moving={n_moving})")


# --------------------------------------------------------------------------------------------
# The classic DWA program's population (DESIGN.md, "Paper parameters")
# --------------------------------------------------------------------------------------------

PROGRAM_BOUNDS = (-1.0, 11.0, -1.0, 11.0)
"""The program's map: its plot's axes only, no walls (its obstacles leave it)."""
PROGRAM_SEED = 2023
"""Root seed of the program's population used for Scenes 1 and 2 (the paper's year, fixed
before any scene was looked at)."""
_PROGRAM_CENTRES = (1.0, 9.0)
_PROGRAM_MAX_SPEED = 0.5


def program_obstacles(rng: np.random.Generator, n: int = 20, *, radius: float = PAPER_RADIUS,
                      centres: tuple[float, float] = _PROGRAM_CENTRES,
                      max_speed: float = _PROGRAM_MAX_SPEED) -> list[LinearObstacle]:
    """Obstacles drawn as the classic DWA program draws them (the paper's Section 4 setting).

    ``n`` discs of ``radius``, centres uniform in ``[c0, c1]²``, headings uniform in [0, 2π),
    speeds uniform in [0, ``max_speed``] (the paper's "ω = [0, 2π], v = [0, 0.5]"), each on a
    straight line for ever (:class:`~edwa_opt.obstacles.LinearObstacle`, they leave the map).
    No rejection: discs may overlap each other, as in the program. Draw order, each as one
    vectorised call: the (n, 2) centres, then the n headings, then the n speeds.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
        Number of obstacles (≥ 0); the program's is 20.
    radius : float
        Radius, m (> 0); the program's 0.5 m.
    centres : (float, float)
        Range of both centre coordinates, m.
    max_speed : float
        Largest speed, m/s (≥ 0).
    """
    require_int("n", n, lo=0)
    require_number("radius", radius, lo=0.0, lo_open=True)
    c0 = require_number("centres (lower)", centres[0])
    require_number("centres (upper)", centres[1], lo=c0)
    require_number("max_speed", max_speed, lo=0.0)
    xy = rng.uniform(centres[0], centres[1], size=(n, 2))
    heading = rng.uniform(0.0, 2 * math.pi, size=n)
    speed = rng.uniform(0.0, max_speed, size=n)
    vel = speed[:, None] * np.stack((np.cos(heading), np.sin(heading)), axis=1)
    return [LinearObstacle(tuple(c), tuple(v), radius) for c, v in zip(xy.tolist(), vel.tolist())]


def program_scene(seed: int, index: int = 0, *, n_obstacles: int = 20,
                  max_steps: int = PAPER_MAX_STEPS) -> Scenario:
    """Scene ``index`` of the program's population with root seed ``seed``.

    Start (0, 0, π/10) at rest, goal (10, 10) with 0.5 m tolerance, dt = 0.1 s, the program's
    map (:data:`PROGRAM_BOUNDS`), and :func:`program_obstacles` drawn from the generator of
    ``numpy.random.SeedSequence(seed, spawn_key=(index,))``: the ``index``-th child of
    ``SeedSequence(seed).spawn(...)``, so each scene of a population is reproducible on its own
    and independent of the others.

    Parameters
    ----------
    seed, index : int
        Root seed and scene number (both ≥ 0).
    n_obstacles : int
        The program's 20 unless changed.
    max_steps : int
        Step cap.
    """
    require_int("seed", seed, lo=0)
    require_int("index", index, lo=0)
    require_int("n_obstacles", n_obstacles, lo=0)
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))
    return Scenario(
        name=f"program_s{seed}_{index}", bounds=PROGRAM_BOUNDS, start=PAPER_START,
        goal=PAPER_GOAL, obstacles=program_obstacles(rng, n_obstacles), goal_tolerance=0.5,
        dt=0.1, max_steps=max_steps,
        description=f"program_scene(seed={seed}, index={index}): the classic DWA program's "
                    f"population ({n_obstacles} straight-line obstacles of radius 0.5 m)")


def program_population(k: int, seed: int = PROGRAM_SEED, **options) -> list[Scenario]:
    """The first ``k`` scenes of the program's population: ``program_scene(seed, i)`` for
    i = 0 … k − 1 (``options`` are passed on)."""
    require_int("k", k, lo=0)
    return [program_scene(seed, i, **options) for i in range(k)]


def route_thirds(scenario: Scenario, reach: float = 1.0, t: float = 0.0) -> tuple[int, int, int]:
    """Obstacles on the straight route, counted by thirds of the way from start to goal.

    An obstacle is on the route when its disc comes within ``reach`` of the start-goal segment
    at time ``t`` (default 1.0 m = 2R, the program's clearance cap: nearer discs are the ones
    its clearance term sees); it is counted in the third of the route its centre projects onto.

    Returns
    -------
    (first, middle, last) : tuple of int
    """
    start, goal = np.asarray(scenario.start[:2]), np.asarray(scenario.goal)
    span = goal - start
    length = float(np.hypot(*span))
    rel = scenario.obstacles.positions([t])[0] - start
    along = rel @ span / length**2                                      # 0 at start, 1 at goal
    across = np.abs(rel[:, 0] * span[1] - rel[:, 1] * span[0]) / length
    ends = np.hypot(*(rel - np.clip(along, 0, 1)[:, None] * span).T)   # distance to segment
    on = (np.where((along >= 0) & (along <= 1), across, ends) - scenario.obstacles.radii) <= reach
    third = np.clip((along * 3).astype(int), 0, 2)
    counts = np.bincount(third[on], minlength=3)
    return int(counts[0]), int(counts[1]), int(counts[2])


def is_scene_1_like(scenario: Scenario) -> bool:
    """Scene 1 as Section 4 describes Figure 4(a)'s initial state: "the obstacles are denser
    near the half-way of travel", and few near the goal ("fewer obstacles" when approaching
    it): more route obstacles (:func:`route_thirds`) in the middle third than in either other."""
    first, middle, last = route_thirds(scenario)
    return middle > first and middle > last


def is_scene_2_like(scenario: Scenario, scene_1: Scenario | None = None) -> bool:
    """Scene 2 as Section 4 describes it: "dense obstacles" in the first part of the route
    (two large fluctuations), "almost no obstacles in the middle part", slight fluctuations
    later, and fewer obstacles than Scene 1. With :func:`route_thirds`: at least 2 in the
    first third and more than in the middle one, at most 1 in the middle, at least 1 in the
    last, and fewer on the route in all than ``scene_1`` (:func:`program_scene_1` by default).
    """
    first, middle, last = route_thirds(scenario)
    reference = sum(route_thirds(program_scene_1() if scene_1 is None else scene_1))
    return first >= 2 and first > middle and middle <= 1 and last >= 1 \
        and first + middle + last < reference


# The first indices of the PROGRAM_SEED population that pass is_scene_1_like and
# is_scene_2_like (tests/edwa_opt/test_fixtures.py re-derives them by scanning from 0).
_SCENE_1_INDEX = 1
_SCENE_2_INDEX = 0


def program_scene_1() -> Scenario:
    """Scene 1 (Figure 4) in the program's style: the first scene of the program's population
    (:func:`program_scene` with :data:`PROGRAM_SEED`, indices 0, 1, 2, … in order) that
    matches the text, :func:`is_scene_1_like`.

    Nothing is placed by hand and nothing is chosen from how a planner does on it: the root
    seed was fixed first, the selection rule only encodes the sentences of Section 4 about the
    scene (evaluated at t = 0, the "initial state" of Figure 4(a)), and the first match is
    taken. The obstacles then move as the program's do (straight lines at up to 0.5 m/s), so
    where they are when the robot passes is as random as in the paper's run.
    """
    scene = program_scene(PROGRAM_SEED, _SCENE_1_INDEX)
    return scene.replace(name="program_scene_1", description=(
        f"Scene 1 in the program's style: program_scene({PROGRAM_SEED}, {_SCENE_1_INDEX}), the "
        f"first of the population denser on the middle third of the route (route_thirds "
        f"{route_thirds(scene)})"))


def program_scene_2() -> Scenario:
    """Scene 2 (Figure 5) in the program's style: the first scene of the same population (the
    same seed and order as :func:`program_scene_1`) that matches :func:`is_scene_2_like`.

    As for Scene 1, only the text's description of the scene enters the choice: dense in the
    first part of the route, almost empty in the middle, a little later on, fewer obstacles on
    the route than Scene 1. All 20 obstacles are kept (Section 4 gives 20 for the simulation;
    "fewer" is read as fewer on the route).
    """
    scene = program_scene(PROGRAM_SEED, _SCENE_2_INDEX)
    return scene.replace(name="program_scene_2", description=(
        f"Scene 2 in the program's style: program_scene({PROGRAM_SEED}, {_SCENE_2_INDEX}), the "
        f"first of the population dense early on the route, almost empty in its middle "
        f"(route_thirds {route_thirds(scene)})"))


FIXTURES: dict[str, Callable[[], Scenario]] = {
    "paper_scene_1": paper_scene_1,
    "paper_scene_2": paper_scene_2,
    "classic": classic,
    "program_scene_1": program_scene_1,
    "program_scene_2": program_scene_2,
}


def get_fixture(name: str) -> Scenario:
    """The fixture called ``name`` (unknown names raise with the nearest match)."""
    try:
        return FIXTURES[name]()
    except KeyError:
        raise unknown_name("fixture", name, FIXTURES) from None
