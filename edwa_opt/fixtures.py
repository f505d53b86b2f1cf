"""Ready-made scenarios: the paper's two scenes, the classic DWA scene, and seeded random scenes.

The paper gives no obstacle coordinates (its Figures 4(a) and 5(a) are not in the text), so
Scene 1 and Scene 2 are built from its description of them, as documented in each function.
Every fixture is a function returning a fresh :class:`~edwa_opt.scenario.Scenario`; the public
mapping :data:`FIXTURES` lists them by name for the command line and for tests.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .obstacles import BouncingObstacle, Obstacle, StaticObstacle
from .scenario import Scenario
from .validation import require_int, require_number, unknown_name

__all__ = ["paper_scene_1", "paper_scene_2", "classic", "random_scene", "FIXTURES", "get_fixture"]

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


FIXTURES: dict[str, Callable[[], Scenario]] = {
    "paper_scene_1": paper_scene_1,
    "paper_scene_2": paper_scene_2,
    "classic": classic,
}


def get_fixture(name: str) -> Scenario:
    """The fixture called ``name`` (unknown names raise with the nearest match)."""
    try:
        return FIXTURES[name]()
    except KeyError:
        raise unknown_name("fixture", name, FIXTURES) from None
