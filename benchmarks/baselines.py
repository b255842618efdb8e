"""What the benchmarks share: the demo problems, the plain scripts a user would write, the
error measure and paired timing.

Only tethersim's public interface is used (``tethersim.simulate``, ``tethersim.Scenario``,
``tethersim.integrate.run``, ``Scenario.to_problem``, ``dataclasses.replace`` on a problem)
and, for the plain scripts, the generated equations of ``tethersim.model._generated``, which
is what a script that wants the same physics would call.

The plain scripts integrate the demo's physical state only (``l, l_dot, phi, phi_dot, alpha,
alpha_dot``, and ``r, r_dot, theta, theta_dot`` on the elliptic orbit); tethersim also
integrates the work of the tension as a quadrature (one more variable), which is not counted
in its favour.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import tethersim
from tethersim.model import _generated

REPO = Path(__file__).resolve().parent.parent
DEMO = REPO / "examples" / "demo.toml"
#: The elliptic variant: the demo's deployment on this orbit, from perigee.
ELLIPTIC_ORBIT = """[orbit]
kind = "elliptic"
perigee_altitude = "300 km"
apogee_altitude = "360 km"
true_anomaly = "0 deg"
"""


# -- the problems -----------------------------------------------------------------------------


def demo_scenario() -> Any:
    """The demo scenario, as a user reads it."""
    return tethersim.Scenario.from_toml(DEMO)


def reference_problems() -> dict[str, Any]:
    """The demo deployment on its circular orbit and on an elliptic one.

    Returns
    -------
    dict of str to Problem
        ``"circular"``: the demo as written (330 km). ``"elliptic"``: the same deployment
        (same duration, 3 periods of the circular orbit) on the orbit of perigee 300 km and
        apogee 360 km, starting at perigee.
    """
    demo = demo_scenario().to_problem()
    text = DEMO.read_text(encoding="utf-8")
    elliptic_text, n = re.subn(r"^\[orbit\].*?(?=^\[)", ELLIPTIC_ORBIT + "\n", text, count=1,
                                flags=re.MULTILINE | re.DOTALL)
    assert n == 1, "the demo has no [orbit] table"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "demo_elliptic.toml"
        path.write_text(elliptic_text, encoding="utf-8")
        orbit = tethersim.Scenario.from_toml(path).to_problem().orbit
    assert demo.formulation == "coupled" and demo.law.name == "linear_feedback"
    assert demo.tension_reference == "lagrangian" and demo.events.on_slack == "clip"
    return {"circular": demo, "elliptic": dataclasses.replace(demo, orbit=orbit)}


def with_tolerance(problem: Any, tolerance: float, engine: str = "heyoka") -> Any:
    """The problem on ``engine`` at ``tolerance``."""
    return dataclasses.replace(problem, solver=dataclasses.replace(problem.solver, engine=engine, tolerance=tolerance))


def output_grid(problem: Any) -> np.ndarray:
    """Output times [s] after t = 0: every ``output_step``, and the end time."""
    n = int(math.floor(problem.duration / problem.output_step + 1e-9))
    grid = np.arange(1, n + 1) * problem.output_step
    if grid[-1] < problem.duration * (1 - 1e-12):
        grid = np.append(grid, problem.duration)
    return grid


# -- the plain scripts ------------------------------------------------------------------------


@dataclass
class Samples:
    """The tether coordinates on the output grid."""

    time: np.ndarray
    l: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    n_rhs: int


@dataclass
class PlainSystem:
    """The demo's equations as a plain script writes them.

    Attributes
    ----------
    rhs : callable
        ``rhs(t, y, taut)``: derivatives of the physical state (``y`` an ndarray), the
        linear-feedback tension written inline when ``taut``, zero otherwise.
    clipped_rhs : callable
        ``clipped_rhs(t, y)``: the same with the tension ``max(demand, 0)``, for a solver
        without events.
    demand : callable
        ``demand(t, y)``: the law's tension [N].
    y0, scale : list of float
        Initial state and the scale of each component (``atol = rtol * scale``).
    k : int
        Index of ``l`` in the state.
    """

    rhs: Callable[[float, np.ndarray, bool], list[float]]
    clipped_rhs: Callable[[float, np.ndarray], list[float]]
    demand: Callable[[float, np.ndarray], float]
    y0: list[float]
    scale: list[float]
    k: int


def plain_system(problem: Any) -> PlainSystem:
    """The right-hand side a user would write for the demo: the generated accelerations of
    the problem's formulation called directly with the parameters as floats, and the
    linear-feedback law ``P = m_star omega^2 [a (l - l_c) + b l_dot / omega + c l_c]``
    inline, ``m_star = (2 m1 + m_t)(2 m2 + m_t) / (4 m) - m_t / 6``."""
    p, law, o, i = problem.params, problem.law, problem.orbit, problem.initial
    a, b, c, l_c = law.a, law.b, law.c, law.l_c
    omega = problem.reference_rate()
    w2 = omega**2
    m1_0, m2, rho, Ix, Iy, Iz, Delta, mu = p.m1_0, p.m2, p.rho, p.Ix, p.Iy, p.Iz, p.Delta, p.mu
    m4 = 4 * (m1_0 + m2)
    sin_cos = math  # the namespace of the generated functions
    if o.kind == "elliptic":
        acc = getattr(_generated, f"{problem.formulation}_elliptic_accelerations")
        params = (m1_0, m2, rho, Ix, Iy, Iz, Delta, mu)

        def rhs(t: float, y: np.ndarray, taut: bool) -> list[float]:
            r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot = state = y.tolist()
            if taut:
                m_t = rho * l
                m_star = (2 * (m1_0 - m_t) + m_t) * (2 * m2 + m_t) / m4 - m_t / 6
                P = m_star * w2 * (a * (l - l_c) + b * l_dot / omega + c * l_c)
            else:
                P = 0.0
            r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot = acc(state, params, P, sin_cos)
            return [r_dot, r_ddot, theta_dot, theta_ddot, l_dot, l_ddot, phi_dot, phi_ddot, alpha_dot, alpha_ddot]

        def clipped_rhs(t: float, y: np.ndarray) -> list[float]:
            r, r_dot, theta, theta_dot, l, l_dot, phi, phi_dot, alpha, alpha_dot = state = y.tolist()
            m_t = rho * l
            m_star = (2 * (m1_0 - m_t) + m_t) * (2 * m2 + m_t) / m4 - m_t / 6
            P = max(m_star * w2 * (a * (l - l_c) + b * l_dot / omega + c * l_c), 0.0)
            r_ddot, theta_ddot, l_ddot, phi_ddot, alpha_ddot = acc(state, params, P, sin_cos)
            return [r_dot, r_ddot, theta_dot, theta_ddot, l_dot, l_ddot, phi_dot, phi_ddot, alpha_dot, alpha_ddot]

        y0 = [o.r, o.r_dot, o.theta, o.theta_dot]
        scale = [o.r, o.r * omega, 1.0, omega]
        k = 4
    else:
        acc = getattr(_generated, f"{problem.formulation}_circular_accelerations")
        params = (m1_0, m2, rho, Ix, Iy, Iz, Delta, omega)

        def rhs(t: float, y: np.ndarray, taut: bool) -> list[float]:
            l, l_dot, phi, phi_dot, alpha, alpha_dot = state = y.tolist()
            if taut:
                m_t = rho * l
                m_star = (2 * (m1_0 - m_t) + m_t) * (2 * m2 + m_t) / m4 - m_t / 6
                P = m_star * w2 * (a * (l - l_c) + b * l_dot / omega + c * l_c)
            else:
                P = 0.0
            l_ddot, phi_ddot, alpha_ddot = acc(state, params, P, sin_cos)
            return [l_dot, l_ddot, phi_dot, phi_ddot, alpha_dot, alpha_ddot]

        def clipped_rhs(t: float, y: np.ndarray) -> list[float]:
            l, l_dot, phi, phi_dot, alpha, alpha_dot = state = y.tolist()
            m_t = rho * l
            m_star = (2 * (m1_0 - m_t) + m_t) * (2 * m2 + m_t) / m4 - m_t / 6
            P = max(m_star * w2 * (a * (l - l_c) + b * l_dot / omega + c * l_c), 0.0)
            l_ddot, phi_ddot, alpha_ddot = acc(state, params, P, sin_cos)
            return [l_dot, l_ddot, phi_dot, phi_ddot, alpha_dot, alpha_ddot]

        y0, scale, k = [], [], 0

    def demand(t: float, y: Sequence[float]) -> float:
        l, l_dot = float(y[k]), float(y[k + 1])
        m_t = rho * l
        m_star = (2 * (m1_0 - m_t) + m_t) * (2 * m2 + m_t) / m4 - m_t / 6
        return m_star * w2 * (a * (l - l_c) + b * l_dot / omega + c * l_c)

    y0 += [i.l, i.l_dot, i.phi, i.phi_dot, i.alpha, i.alpha_dot]
    scale += [l_c, l_c * omega, 1.0, omega, 1.0, omega]
    return PlainSystem(rhs, clipped_rhs, demand, y0, scale, k)


def dop853_script(problem: Any, rtol: float, system: PlainSystem | None = None) -> Samples:
    """The demo with scipy ``solve_ivp(method="DOP853")``, as a script would do it.

    The slack phase (the law asks for ``P < 0`` while the tether is short, and the demo clips
    the tension to zero) is a terminal event on the sign of the law's demand and a restart
    with the tension switched on or off: the switches are located. ``atol`` is ``rtol``
    times the scale of each component.
    """
    from scipy.integrate import solve_ivp

    system = system or plain_system(problem)
    rhs, demand, k = system.rhs, system.demand, system.k

    def slack(t: float, y: np.ndarray, taut: bool) -> float:
        return demand(t, y)

    # solve_ivp reads these attributes of an event function; a plain function declares none.
    setattr(slack, "terminal", True)
    grid = output_grid(problem)
    atol = rtol * np.array(system.scale)
    t, y = 0.0, np.array(system.y0)
    taut = demand(t, y) >= 0.0
    times, states, n_rhs = [], [], 0
    while True:
        # Taut: stop where the demand falls through zero; slack: where it rises through zero.
        setattr(slack, "direction", -1.0 if taut else 1.0)
        sol = solve_ivp(rhs, (t, problem.duration), y, method="DOP853", t_eval=grid[grid > t], events=slack,
                        args=(taut,), rtol=rtol, atol=atol)
        times.append(sol.t)
        states.append(sol.y)
        n_rhs += sol.nfev
        if sol.status != 1:
            break
        t, y, taut = float(sol.t_events[0][0]), sol.y_events[0][0], not taut
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y_all = np.concatenate(states, axis=1)
    return Samples(np.concatenate(times), y_all[k], y_all[k + 2], y_all[k + 4], n_rhs)


def odeint_script(problem: Any, rtol: float, system: PlainSystem | None = None) -> Samples:
    """The demo with scipy ``odeint`` (LSODA), as a script would do it.

    ``odeint`` has no events: the slack tether is the tension ``max(demand, 0)`` in the
    right-hand side (the same equations as the located switches, left to the step-size
    control). ``atol`` is ``rtol`` times the scale of each component.
    """
    from scipy.integrate import odeint

    system = system or plain_system(problem)
    grid = output_grid(problem)
    times = np.concatenate([[0.0], grid])
    y, info = odeint(system.clipped_rhs, np.array(system.y0), times, rtol=rtol, atol=rtol * np.array(system.scale),
                     tfirst=True, full_output=True, mxstep=100_000)
    if info["message"] != "Integration successful.":
        raise RuntimeError(f"odeint failed: {info['message']}")
    k = system.k
    return Samples(grid, y[1:, k], y[1:, k + 2], y[1:, k + 4], int(info["nfe"][-1]))


BASELINES: dict[str, Callable[..., Samples]] = {"DOP853": dop853_script, "odeint": odeint_script}


# -- accuracy ---------------------------------------------------------------------------------


def on_grid(trajectory: Any, grid: np.ndarray) -> Samples:
    """The tether coordinates of a tethersim trajectory at the output grid (event rows dropped)."""
    rows = np.minimum(np.searchsorted(trajectory.time, grid), trajectory.time.size - 1)
    if not np.array_equal(trajectory.time[rows], grid):
        raise RuntimeError("the trajectory does not hold every output time")
    s = trajectory.state[rows]
    return Samples(grid, s[:, 4], s[:, 6], s[:, 8], trajectory.n_steps)


def error(result: Samples, reference: Samples, l_scale: float) -> float:
    """Largest of |phi - phi_ref|, |alpha - alpha_ref| [rad] and |l - l_ref| / l_scale on the grid."""
    if not np.array_equal(result.time, reference.time):
        raise RuntimeError("the two results are not on the same grid")
    return float(max(np.max(np.abs(result.phi - reference.phi)), np.max(np.abs(result.alpha - reference.alpha)),
                     np.max(np.abs(result.l - reference.l)) / l_scale))


def loosest_matching(scan: dict[float, float], target: float) -> tuple[float, bool]:
    """The largest tolerance of ``scan`` (tolerance -> achieved error) whose error is at most
    ``target``, and whether one is; if none is, the tolerance of the smallest error."""
    matching = [tol for tol, err in scan.items() if err <= target]
    if matching:
        return max(matching), True
    return min(scan, key=scan.__getitem__), False


# -- timing -----------------------------------------------------------------------------------


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages, as text."""
    try:
        return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load ?"


def wall_time(function: Callable[[], object]) -> float:
    """Seconds one call of ``function`` takes."""
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


@dataclass
class Paired:
    """Times of a slow side and of fast sides measured in the same rounds.

    Attributes
    ----------
    slow : list of float
        The slow side's time in each round [s].
    fast : dict of str to list of list of float
        Each fast side's times in each round [s].
    """

    slow: list[float]
    fast: dict[str, list[list[float]]]

    def ratio(self, name: str) -> float:
        """Median over the rounds of the round's slow time over the median time of ``name``
        in the same round (a slow spell of the machine that spans a round hits both)."""
        return paired_ratio(self.slow, self.fast[name])

    def median(self, name: str) -> float:
        """Median time of ``name`` over every run [s]."""
        return statistics.median(x for round_ in self.fast[name] for x in round_)


def paired_ratio(slow: Sequence[float], fast: Sequence[Sequence[float]]) -> float:
    """Median over the rounds of ``slow[i] / median(fast[i])``."""
    if len(slow) != len(fast) or not slow:
        raise ValueError("one slow time and some fast times are needed per round")
    return statistics.median(s / statistics.median(f) for s, f in zip(slow, fast))


def paired_times(slow: Callable[[], object], fast: dict[str, Callable[[], object]], rounds: int,
                 fast_per_round: int) -> Paired:
    """Each round: ``slow`` once, then each of ``fast`` ``fast_per_round`` times, alternated."""
    result = Paired([], {name: [] for name in fast})
    for _ in range(rounds):
        result.slow.append(wall_time(slow))
        times: dict[str, list[float]] = {name: [] for name in fast}
        for _ in range(fast_per_round):
            for name, function in fast.items():
                times[name].append(wall_time(function))
        for name in fast:
            result.fast[name].append(times[name])
    return result
