"""Each stepper converges at its order.

Known answer: at tiny torque amplitude the filament (straight along x, tethered at bead 0)
obeys the *linear* transverse equations

    overdamped:  Z ẏ = −K y + B T(t)
    inertial:    m ÿ + Z ẏ + K y = B T(t)

with Z = diag(ζ⊥ of each bead), K = κ/b³ DᵀD + k_t e₀e₀ᵀ (D the second difference), B = Dᵀ/b
and T_j(t) = T1 sin(k s_j − ωt) + T2 sin(k s_j − 2ωt + ψ). Their exact solution (particular
harmonic response plus the decaying homogeneous part) is built here from linear algebra
alone; the nonlinear code at amplitude 1e-6 differs from it by O(amplitude²), far below the
time-discretisation errors measured. Plus self-convergence on the full nonlinear beat.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh, expm

from flagella.simulation import _kernels as K
from flagella.simulation.fast import BDF2History, run_fast
from flagella.simulation.model import build_model, straight_state
from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.reference import run_reference
from flagella.simulation.run import simulate

SCALE = 1e-6
PARAMS = FilamentParams(T1=0.65 * SCALE, T2=0.2 * 0.65 * SCALE, psi=1.0)


def _linear_system(model):
    n = model.n
    D = np.zeros((n - 2, n))
    for j in range(n - 2):
        D[j, j:j + 3] = (1.0, -2.0, 1.0)
    Kmat = model.p[2] * D.T @ D  # κ/b³ DᵀD
    Kmat[0, 0] += model.p[3]  # tether
    Z = np.diag(model.zeta_perp)
    B = D.T / model.b0
    w = model.omega
    k = 2 * np.pi / model.params.wavelength_um
    s = model.joint_s_um
    # the model's torque amplitude per joint (T1, T2 times the active fraction of the joint)
    a = model.t1[1:-1] * np.exp(1j * k * s)  # T = Im(a e^{-iωt} + ...)
    b = model.t2[1:-1] * np.exp(1j * (k * s + model.params.psi))
    return Kmat, Z, B, ((a, w), (b, 2 * w))


def exact_overdamped(model, t):
    """y(t) of Z ẏ = −K y + B T(t), y(0) = 0."""
    Kmat, Z, B, harm = _linear_system(model)
    lam, V = eigh(Kmat, Z)  # Vᵀ Z V = I

    def yp(tt):
        out = np.zeros(model.n)
        for f, om in harm:
            Y = np.linalg.solve(Kmat - 1j * om * Z, B @ f)
            out += np.imag(Y * np.exp(-1j * om * tt))
        return out

    y0 = -yp(0.0)
    return yp(t) + V @ (np.exp(-lam * t) * (V.T @ (Z @ y0)))


def exact_inertial(model, t):
    """y(t) of m ÿ + Z ẏ + K y = B T(t), y(0) = ẏ(0) = 0."""
    Kmat, Z, B, harm = _linear_system(model)
    m = model.mass
    n = model.n

    def yp(tt):
        y = np.zeros(n)
        v = np.zeros(n)
        for f, om in harm:
            Y = np.linalg.solve(Kmat - 1j * om * Z - om**2 * m * np.eye(n), B @ f)
            e = np.exp(-1j * om * tt)
            y += np.imag(Y * e)
            v += np.imag(-1j * om * Y * e)
        return y, v

    y0, v0 = yp(0.0)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kmat / m, -Z / m]])
    hom = expm(A * t) @ np.concatenate([-y0, -v0])
    return yp(t)[0] + hom[:n]


def _run_fast(stepper, steps, t_end, model):
    h = t_end / steps
    x = straight_state(model)
    out = np.empty((1, model.n, 2))
    st, _, _ = run_fast(model, x, 0, steps, h, np.array([t_end]), out, np.zeros((4, model.n)),
                        accumulate=False, max_strain=0.5, stepper=stepper,
                        history=BDF2History(model.n), newton_tol_um=1e-14, newton_max=20)
    assert st == K.STATUS_OK
    return x[:, 1]


def _order(hs, errs):
    return np.polyfit(np.log(hs), np.log(errs), 1)[0]


def _fast_errors(stepper, model, t_end, steps):
    exact = exact_overdamped(model, t_end)
    errs = np.array([np.abs(_run_fast(stepper, s, t_end, model) - exact).max() for s in steps])
    return errs / np.abs(exact).max()


def test_bdf2_converges_at_order_two_to_the_exact_linear_solution():
    model = build_model(PARAMS)
    t_end = 0.5 / PARAMS.beat_hz  # half a beat from the sudden switch-on, transients included
    steps = np.array([25, 50, 100, 200])
    rel = _fast_errors("bdf2", model, t_end, steps)
    p = _order(t_end / steps, rel)
    assert 1.9 < p < 2.2, (p, rel)
    assert rel[-1] < 1e-4


def test_ros2_order_two_when_not_stiff_and_order_reduction_when_stiff():
    """ROS2 (stage order 1) is a W-method of classical order 2; on stiff forced problems
    Rosenbrock methods lose order (observed ~1.3-1.6 here), and recover order 2 as the
    stiffness ratio h·λ_max falls (soft filament: κ and tether 1000× weaker)."""
    t_end = 0.5 / PARAMS.beat_hz
    steps = np.array([50, 100, 200, 400])
    stiff = _fast_errors("ros2", build_model(PARAMS), t_end, steps)
    soft = _fast_errors("ros2", build_model(PARAMS.replace(kappa=1e-3, tether_stiffness=1e-3)),
                        t_end, steps)
    p_stiff = np.diff(np.log(stiff)) / np.diff(np.log(1.0 / steps))
    p_soft = np.diff(np.log(soft)) / np.diff(np.log(1.0 / steps))
    assert np.all((p_stiff > 1.2) & (p_stiff < 1.8)), p_stiff
    assert p_soft[-1] > 1.8 and np.all(np.diff(p_soft) > 0), p_soft
    assert stiff[-1] < 3e-3


def test_verlet_converges_at_order_two_to_the_exact_linear_solution():
    model = build_model(PARAMS)
    t_end = 2e-4  # many bond-vibration periods; the step limit is ~1 µs
    exact = exact_inertial(model, t_end)
    hs = np.array([8e-7, 4e-7, 2e-7, 1e-7])
    errs = []
    for h in hs:
        x = straight_state(model)
        v = np.zeros_like(x)
        out = np.empty((1, model.n, 2))
        st, t, nst = run_reference(model, x, v, 0.0, t_end, np.array([t_end]), out,
                                   np.zeros((4, model.n)), h_max=h, displacement_tol_um=1.0,
                                   accumulate=False, max_strain=0.5)
        assert st == K.STATUS_OK and nst == int(round(t_end / h))
        errs.append(np.abs(x[:, 1] - exact).max())
    errs = np.array(errs)
    p = _order(hs, errs)
    assert 1.8 < p < 2.3, (p, errs / np.abs(exact).max())
    assert errs[-1] / np.abs(exact).max() < 1e-3


def test_bdf2_self_convergence_on_the_nonlinear_beat():
    """Differences between successive halvings of the step fall by ~4 (order 2)."""
    opts = SimOptions(discretisation="paper", transient_beats=1, ramp_beats=1.0,
                      newton_tol_um=1e-9, newton_max=30)
    tips = []
    for spb in (100, 200, 400, 800):
        r = simulate(PARAMS.replace(T1=0.65, T2=0.13), duration_s=2 / 30, fps=300,
                     options=opts.replace(steps_per_beat=spb))
        tips.append(r.beads_um[:, -1, :])
    d = [np.abs(tips[i] - tips[i + 1]).max() for i in range(3)]
    ratios = np.array(d[:-1]) / np.array(d[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.5)), (d, ratios)
    assert d[-1] < 0.01  # µm, 400 vs 800 steps per beat
