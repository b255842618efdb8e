"""Measure the size of the errors of the printed model (formulation ``paper``) with tethersim.

Run from anywhere::

    python docs/scripts/paper_errors.py

Every measured number quoted in ``docs/model.md`` (sections 5, 6, 7.2, 7.5 and 8) is printed
by this script. All runs start from the demo scenario
``examples/demo.toml`` (heyoka engine, Taylor tolerance 1e-14 as in the scenario, unless a
line says otherwise); every variation is a ``dataclasses.replace`` of that Problem.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from tethersim.control.tension import LinearFeedback, UniformDeployment
from tethersim.integrate import EllipticOrbit, InitialTetherState, run
from tethersim.model import _generated as gen
from tethersim.model import equations
from tethersim.io.scenario import Scenario
from tethersim.simulation import simulate

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "demo.toml"
L_STATION = 25e3  # m, the demo's commanded length l_c


def demo_problem():
    """The demo scenario as a Problem (circular orbit, coupled, linear feedback)."""
    return Scenario.from_toml(DEMO).to_problem()


def circular_params(problem, Delta=None):
    """Parameters of the circular form: (m1_0, m2, rho, Ix, Iy, Iz, Delta, omega)."""
    p = problem.params.as_tuple()
    delta = p[6] if Delta is None else Delta
    return p[:6] + (delta, problem.reference_rate())


def hold_tension(formulation, problem, l, phi=0.0):
    """Tension [N] that keeps the length still (l_ddot = 0) at rest in the orbital frame."""
    state = [l, 0.0, phi, 0.0, 0.0, 0.0]
    return equations(formulation, "circular").tension_for_length_acceleration(state, circular_params(problem), 0.0, math)


def equilibrium_tension_formula(problem, l):
    """docs/model.md, section 7: P_eq = 3 omega^2 m1 (m2 + m_t/2) l / m [N]."""
    p, w = problem.params, problem.reference_rate()
    m_t = p.rho * l
    return 3 * w**2 * (p.m1_0 - m_t) * (p.m2 + m_t / 2) * l / p.total_mass


# --- (a) equilibrium tension ----------------------------------------------------------------


def part_a(problem):
    print("(a) Tension that holds a vertical 25 km tether still (demo system, circular 330 km)")
    formula = equilibrium_tension_formula(problem, L_STATION)
    print(f"    P_eq (docs/model.md)               = {formula:.6f} N")
    for f in ("coupled", "corrected", "paper"):
        P = hold_tension(f, problem, L_STATION)
        print(f"    {f:9s} length equation     = {P:.6f} N   ratio to P_eq = {P / formula:.15f}")


# --- (b) the demo deployment, paper against coupled -------------------------------------------


def summarise(ds):
    deg = math.degrees
    l = ds.l.values
    beyond = np.nonzero(l > 2 * L_STATION)[0]
    return dict(
        l_final=float(l[-1]),
        phi_max=deg(float(np.abs(ds.phi.values).max())),
        phi_final=deg(float(ds.phi.values[-1])),
        P_max=float(ds.tension.values.max()),
        alpha_max=deg(float(np.abs(ds.alpha.values).max())),
        beta_max=deg(float(np.abs(ds.spacecraft_vertical_angle.values).max())),
        t_2lc=float(ds.time.values[beyond[0]]) if beyond.size else math.nan,
        status=ds.attrs["status"],
        retension=[e["time"] for e in json.loads(ds.attrs["events"]) if e["kind"] == "retension"],
    )


def part_b(problem):
    print("(b) Demo deployment (3 orbits, circular 330 km, tolerance 1e-14)")
    law = problem.law
    doubled = LinearFeedback(a=2 * law.a, b=2 * law.b, c=2 * law.c, l_c=law.l_c)
    cases = [
        ("coupled, demo law", dataclasses.replace(problem, formulation="coupled")),
        ("paper, demo law", dataclasses.replace(problem, formulation="paper")),
        ("paper, gains a, b, c doubled", dataclasses.replace(problem, formulation="paper", law=doubled)),
    ]
    w = problem.reference_rate()
    m_star = lambda l: gen.mass_functions(l, problem.params.m1_0, problem.params.m2, problem.params.rho)[2] / l**2  # noqa: E731
    c_exact = equilibrium_tension_formula(problem, law.l_c) / (m_star(law.l_c) * w**2 * law.l_c)
    station = brentq(lambda l: m_star(l) * w**2 * (law.a * (l - law.l_c) + law.c * law.l_c)
                     - hold_tension("coupled", problem, l), 1e3, 1e5, xtol=1e-9)  # m
    print(f"    P_eq / (m_star omega^2 l_c) = {c_exact:.5f} (demo c = {law.c}); station of the demo law under coupled: "
          f"{station:.3f} m")
    print(f"    {'case':30s} {'l_final [m]':>14s} {'max|phi| [deg]':>14s} {'phi_end [deg]':>13s} "
          f"{'max P [N]':>12s} {'max|alpha| [deg]':>16s} {'max|phi+alpha| [deg]':>20s} {'l > 2 l_c at [s]':>16s}")
    for name, pb in cases:
        s = summarise(simulate(pb))
        print(f"    {name:30s} {s['l_final']:14.6g} {s['phi_max']:14.4f} {s['phi_final']:13.4f} {s['P_max']:12.6g} "
              f"{s['alpha_max']:16.4f} {s['beta_max']:20.4f} {s['t_2lc']:16.6g}   ({s['status']}; "
              f"tension clipped to 0 until t = {', '.join(f'{t:.1f}' for t in s['retension'])} s)")


# --- (c) the body gravity gradient and the tension moment -------------------------------------


def body_acceleration(formulation, problem, l, phi, alpha, P, Delta=None):
    """Absolute angular acceleration of the spacecraft, phi_ddot + alpha_ddot [rad/s^2], at rest."""
    acc = equations(formulation, "circular").accelerations(
        [l, 0.0, phi, 0.0, alpha, 0.0], circular_params(problem, Delta), P, math)
    return acc[1] + acc[2]


def body_equilibrium(formulation, problem, l, phi, P, Delta=None):
    """Spacecraft angle alpha [rad] at which its absolute acceleration vanishes, tether frozen at phi."""
    f = lambda a: body_acceleration(formulation, problem, l, phi, a, P, Delta)  # noqa: E731
    return brentq(f, -1.2, 1.2, xtol=1e-15)  # rad


def body_frequency(formulation, problem, l, phi, alpha, P, Delta=None, h=1e-6):
    """sqrt(-d(body acceleration)/d alpha) [rad/s] with the tether frozen at phi; ``h`` is the step [rad]."""
    k = -(body_acceleration(formulation, problem, l, phi, alpha + h, P, Delta)
          - body_acceleration(formulation, problem, l, phi, alpha - h, P, Delta)) / (2 * h)
    return math.sqrt(k)


def stiffness(formulation, problem, l, P, h=1e-7):
    """K [s^-2] with q_ddot = -K q for q = (phi, alpha), length frozen; ``h`` is the step [rad]."""
    K = np.empty((2, 2))
    params = circular_params(problem)
    eqs = equations(formulation, "circular")
    for j, index in enumerate((2, 4)):
        plus, minus = [l, 0.0, 0.0, 0.0, 0.0, 0.0], [l, 0.0, 0.0, 0.0, 0.0, 0.0]
        plus[index], minus[index] = h, -h
        a_plus, a_minus = eqs.accelerations(plus, params, P, math), eqs.accelerations(minus, params, P, math)
        K[0, j] = -(a_plus[1] - a_minus[1]) / (2 * h)
        K[1, j] = -(a_plus[2] - a_minus[2]) / (2 * h)
    return K


def measured_body_frequency(problem, formulation, l):
    """Body-mode frequency [rad/s] from a locked-length run (uniform programme at 0 m/s)."""
    P = hold_tension(formulation, problem, l)
    K = stiffness(formulation, problem, l, P)
    values, vectors = np.linalg.eig(K)
    mode = int(np.argmax(values))
    shape = vectors[:, mode] / np.abs(vectors[:, mode]).max() * 1e-5  # rad
    frequency = math.sqrt(values[mode])
    periods = 20
    duration = periods * 2 * math.pi / frequency
    pb = dataclasses.replace(
        problem, formulation=formulation, law=UniformDeployment(rate=0.0), duration=duration,
        output_step=duration / (periods * 200), initial=InitialTetherState(l, 0.0, shape[0], 0.0, shape[1], 0.0),
        events=dataclasses.replace(problem.events, on_slack="stop"))
    tr = run(pb)
    left = np.linalg.inv(vectors)[mode]
    x = left[0] * tr.state[:, 6] + left[1] * tr.state[:, 8]
    crossings = CubicSpline(tr.time, x).roots(extrapolate=False)
    half_period = np.polyfit(np.arange(crossings.size), crossings, 1)[0]
    return math.pi / half_period, frequency


def part_c(problem):
    w = problem.reference_rate()
    l = L_STATION
    P = equilibrium_tension_formula(problem, l)
    phi = math.radians(10.0)  # rad
    deg = math.degrees
    print(f"(c) Spacecraft moments and attitude, tether frozen at 25 km, P = P_eq = {P:.6f} N, omega = {w:.9e} rad/s")
    p = problem.params.as_tuple()
    for alpha, label in ((0.0, "body along the tether (alpha = 0)"), (-phi, "body along the vertical (alpha = -phi)")):
        state = [problem.orbit.radius, 0.0, 0.0, w, l, 0.0, phi, 0.0, alpha, 0.0]
        print(f"    phi = 10 deg, {label}:")
        for f in ("coupled", "paper"):
            tm = getattr(gen, f"{f}_tension_moment")(state, p, P, math)
            gg = getattr(gen, f"{f}_gravity_gradient_moment")(state, p, math)
            print(f"      {f:8s} tension moment = {tm:+.6e} N m   gravity-gradient moment = {gg:+.6e} N m")
    print("    Equilibrium attitude of the spacecraft for a tether frozen at phi = 10 deg:")
    for Delta in (None, 0.0):  # m (None: the demo's 1.2 m)
        tag = "Delta = 1.2 m" if Delta is None else "Delta = 0    "
        for f in ("coupled", "paper"):
            a = body_equilibrium(f, problem, l, phi, P, Delta)
            fr = body_frequency(f, problem, l, phi, a, P, Delta)
            print(f"      {tag} {f:8s} alpha = {deg(a):+9.4f} deg  phi + alpha = {deg(phi + a):+9.4f} deg  "
                  f"body frequency = {fr:.6e} rad/s = {fr / w:.5f} omega")
    _, _, I_C, _ = gen.mass_functions(l, problem.params.m1_0, problem.params.m2, problem.params.rho)
    pr = problem.params
    k_t, k_b, g_b = P * pr.Delta / I_C, P * pr.Delta / pr.Iz, 3 * w**2 * (pr.Iy - pr.Ix) / pr.Iz
    print(f"    Stiffness terms at 25 km: k_t = {k_t:.3e} s^-2, k_b = {k_b:.4e} s^-2, g_b = {g_b:.4e} s^-2, "
          f"Omega_alpha = sqrt(k_b + k_t + g_b) = {math.sqrt(k_b + k_t + g_b) / w:.4f} omega, Iz / I_C = {pr.Iz / I_C:.2e}")
    print("    Locked 25 km tether, phi = alpha = 0, each formulation with the tension its length equation needs:")
    for f in ("coupled", "paper"):
        Ph = hold_tension(f, problem, l)
        values = np.sort(np.linalg.eigvals(stiffness(f, problem, l, Ph)).real)
        measured, linear = measured_body_frequency(problem, f, l)
        print(f"      {f:8s} P = {Ph:.6f} N  tether mode = {math.sqrt(values[0]) / w:.6f} omega  "
              f"body mode = {math.sqrt(values[1]) / w:.5f} omega (linearised), "
              f"{measured / w:.5f} omega (run, 20 periods, amplitude 1e-5 rad)")


# --- (d) the first integral K on an elliptic-form run ------------------------------------------


def part_d(problem):
    print("(d) First integral K over the demo (3 orbits), elliptic form started on the circular orbit, tolerance 1e-14")
    r = problem.orbit.radius
    orbit = EllipticOrbit(r=r, r_dot=0.0, theta=0.0, theta_dot=problem.reference_rate(), semi_major_axis=r)
    law = problem.law
    doubled = LinearFeedback(a=2 * law.a, b=2 * law.b, c=2 * law.c, l_c=law.l_c)
    # The paper with the demo law runs away to thousands of km (part b): it is left out here.
    for name, f, lw in (("coupled", "coupled", law), ("corrected", "corrected", law),
                        ("paper, gains doubled", "paper", doubled)):
        ds = simulate(dataclasses.replace(problem, orbit=orbit, formulation=f, law=lw))
        K = ds.first_integral.values
        drift = np.abs(K - K[0]).max() / abs(K[0])
        print(f"    {name:20s} max |K - K0| / |K0| = {drift:.3e}   (K0 = {K[0]:.9e} kg m^2/s)")
    _, _, I_C, _ = gen.mass_functions(L_STATION, problem.params.m1_0, problem.params.m2, problem.params.rho)
    print(f"    I_C / (m r^2) at 25 km = {I_C / (problem.params.total_mass * r**2):.3e}")


# --- (e) the work-energy balance -------------------------------------------------------------


def part_e(problem):
    print("(e) Work-energy balance E - E0 - W (circular demo, E = Jacobi integral, W = tension_work, tolerance 1e-14)")
    law = problem.law
    doubled = LinearFeedback(a=2 * law.a, b=2 * law.b, c=2 * law.c, l_c=law.l_c)
    cases = [("coupled, demo law", "coupled", law), ("paper, demo law", "paper", law),
             ("paper, gains doubled", "paper", doubled)]
    for name, f, lw in cases:
        ds = simulate(dataclasses.replace(problem, formulation=f, law=lw))
        E, W = ds.energy.values, ds.tension_work.values
        error = E - E[0] - W
        print(f"    {name:22s} max|E - E0 - W| / max|W| = {np.abs(error).max() / np.abs(W).max():.3e}   "
              f"at the end: (E - E0 - W) / |W| = {error[-1] / abs(W[-1]):+.4f}   W_end = {W[-1]:.6g} J")


# --- what the model neglects -------------------------------------------------------------------


def exact_hanging_tension(problem, l, below=True, n=20001):
    """Tension [N] at the spacecraft end of a radial tether in exact inverse-square gravity.

    Relative equilibrium of the rigid radial configuration: the rate Omega balances the
    total force, the tension at the exit carries everything beyond it. The system centre
    of mass is at the demo orbit radius; the tether is integrated by the trapezoid rule.
    """
    p = problem.params
    mu, r = p.mu, problem.orbit.radius
    m_t = p.rho * l
    m1, m2 = p.m1_0 - m_t, p.m2
    m = p.total_mass
    r1 = (m2 + m_t / 2) * l / m  # C to spacecraft
    sign = 1.0 if below else -1.0  # end body below (towards the planet) or above
    s1 = r + sign * r1
    s2 = s1 - sign * l
    s = np.linspace(s1, s2, n)
    lam = np.full(n, p.rho)
    trapz = lambda y: float(np.sum((y[1:] + y[:-1]) / 2 * np.abs(np.diff(s))))  # noqa: E731
    Omega2 = (m1 * mu / s1**2 + m2 * mu / s2**2 + trapz(lam * mu / s**2)) / (m1 * s1 + m2 * s2 + trapz(lam * s))
    g = lambda x: mu / x**2 - Omega2 * x  # noqa: E731  net inward acceleration in the rotating frame
    return sign * (m2 * g(s2) + trapz(lam * g(s)))


def part_neglected(problem):
    print("Neglected terms, demo system at 25 km")
    P = equilibrium_tension_formula(problem, L_STATION)
    for below in (True, False):
        exact = exact_hanging_tension(problem, L_STATION, below)
        print(f"    exact inverse-square tension, end body {'below' if below else 'above'}: {exact:.6f} N, "
              f"relative to P_eq: {exact / P - 1:+.4%}")
    ds = simulate(problem)
    rho = problem.params.rho
    correction = 0.5 * rho * ds.l_dot.values**2
    print(f"    exit tension - P = rho l_dot^2 / 2: at l_dot(0) = {ds.l_dot.values[0]:.3g} m/s: {correction[0]:.3e} N; "
          f"largest over the demo: {correction.max():.3e} N; max P = {ds.tension.values.max():.4f} N")


# --- the order estimate of the quasi-steady test -------------------------------------------


def part_quasi_steady(problem):
    """The heavy-tether case of tests/physics/test_analytic.py, on the demo spacecraft with Delta = 0."""
    print("Quasi-steady deflection, heavy tether (rho = 1e-2 kg/m, Delta = 0, l = 5 -> 10 km, tolerance 1e-15)")
    params = dataclasses.replace(problem.params, rho=1e-2, Delta=0.0)  # kg/m, m
    w = problem.reference_rate()

    def phi_qs(l, rate):
        _, _, I_C, dI_C = gen.mass_functions(l, params.m1_0, params.m2, params.rho)
        return -0.5 * np.arcsin(2 / (3 * w) * dI_C * rate / I_C)

    l0, l1 = 5e3, 10e3  # m
    for rate in (0.25, 0.5):  # m/s
        duration = (l1 - l0) / rate
        h = 1.0  # s, central difference for the initial rate of phi_qs
        phi0 = float(phi_qs(l0, rate))
        phi_dot0 = float((phi_qs(l0 + rate * h, rate) - phi_qs(l0 - rate * h, rate)) / (2 * h))
        pb = dataclasses.replace(
            problem, params=params, law=UniformDeployment(rate=rate), duration=duration, output_step=duration / 400,
            initial=InitialTetherState(l0, rate, phi0, phi_dot0, 0.0, 0.0),
            events=dataclasses.replace(problem.events, on_slack="stop"),
            solver=dataclasses.replace(problem.solver, tolerance=1e-15))
        tr = run(pb)
        l, phi = tr.state[:, 4], tr.state[:, 6]
        eps = rate / (w * l0)
        deviation = float(np.abs(phi - phi_qs(l, rate)).max())
        massless = float(np.abs(phi + 0.5 * np.arcsin(4 * rate / (3 * w * l))).max())
        print(f"    l_dot = {rate} m/s: eps = {eps:.4f}, max|phi - phi_qs| = {deviation:.3e} rad = {deviation / eps**3:.3f} eps^3, "
              f"max|phi - phi_massless| = {massless:.3e} rad, ratio = {deviation / massless / eps**2:.3f} eps^2")


def part_groups(problem):
    p, L = problem.params, problem.orbit.radius
    m = p.total_mass
    print("Dimensionless groups of the demo (L = orbit radius)")
    print(f"    m2_bar = {p.m2 / m:.4e}, rho_bar = {p.rho * L / m:.5f}, j_z = {p.Iz / (m * L**2):.3e}, "
          f"kappa = {(p.Ix - p.Iy) / p.Iz}, delta = {p.Delta / L:.3e}, lam(25 km) = {L_STATION / L:.3e}")


def main():
    problem = demo_problem()
    for part in (part_a, part_b, part_c, part_d, part_e, part_neglected, part_quasi_steady, part_groups):
        part(problem)
        print()


if __name__ == "__main__":
    main()
