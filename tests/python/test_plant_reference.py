"""QuadPlant.fmu's physics against an independent reference: the equations of motion written
again here from the source paper and docs/design.md, integrated with scipy.

Oracle
------
The right-hand side below comes from the paper (/work/shared/paper, Eq. 1 and Eq. 2, Table 2)
and docs/design.md §1–§2, not from the Rust code:

- Eq. 1, '+' layout (rotor 1 on +x, 2 on −y, 3 on −x, 4 on +y), u_i = ω_i²:
  U1 = k Σu_i,  U2 = l k (u4 − u2),  U3 = l k (u3 − u1),  U4 = b (u1 − u2 + u3 − u4),
  ω_δ = ω1 − ω2 + ω3 − ω4.
- Translation (both models, design §2.1), world frame, z up, ZYX Euler angles:
  m v̇ = U1 R e_z − m g e_z − A ∘ (v − w),
  R e_z = (cψ sθ cφ + sψ sφ, sψ sθ cφ − cψ sφ, cφ cθ), w the wind input.
- `paper` (design §2.2): Eq. 2 as printed, Euler rates standing in for body rates,
  φ̈ = (Iyy − Izz)/Ixx θ̇ψ̇ − I_M ω_δ/Ixx θ̇ + τ_φ/Ixx − A_φ φ̇/Ixx, and likewise θ̈ (gyroscopic
  term +I_M ω_δ/Iyy φ̇) and ψ̈ (no gyroscopic term).
- `full` (design §2.3): body rates ν = W(η) η̇, W = [[1, 0, −sθ], [0, cφ, sφ cθ],
  [0, −sφ, cφ cθ]]; Euler's equation with spinning rotors I ν̇ + ν × (I ν) + ν × h_r = τ − D ν,
  D = diag(A_φ, A_θ, A_ψ) on body rates. The rotor momentum comes from per-rotor spin signs: the
  body feels the reaction −s_i b ω_i² about z, so matching U4's signs (+, −, +, −) gives
  s = (−1, +1, −1, +1) and h_r = I_M Σ s_i ω_i e_z (= −I_M ω_δ e_z).
  η̈ = W⁻¹ (ν̇ − Ẇ η̇), W⁻¹ and Ẇ differentiated by hand and checked numerically below.

QuadPlant has no motor lag (design §10.3: τ_m fixed at 0, speeds = command; `plant.tau_m` is
set to 0 should it ever appear) and ground contact is switched off; the vehicle starts at
z = 5 m and stays far above the ground, so the dynamics are smooth within every held interval.
Inputs are kept inside [w_min, w_max], so the FMU's input clamp never acts.

Problem solved by both sides
----------------------------
A varied motor-speed profile (thrust, roll, pitch and yaw differentials at different
frequencies; roll and pitch swing by more than 0.3 rad, yaw by more than 1 rad) and a
time-varying nonzero wind, sampled at the communication points t_k = k·H (H = 10 ms) and held
(zero-order hold) over [t_k, t_k+1): fmpy is given the same held signal (duplicated time rows,
so it applies u_k at t_k in CS and makes t_k an input event in ME). The reference integrates
each held interval separately with scipy's DOP853 at rtol = atol = 1e-12. The airframe is
Table 2 with its symmetric pairs broken (Iyy ≠ Ixx, A_y ≠ A_x ≠ A_z, A_θ ≠ A_φ), so an
exchanged axis cannot cancel out. Errors are max over time of |X − REF| / max(1, max|REF|),
per state, and the max over the 12 states.

Tolerances
----------
- Co-Simulation: fixed-step RK4 at sim.dt = h = 1 ms inside. RK4's global error is C h⁴. The
  test integrates the reference equations with its own RK4 at h and at h/2 (same held inputs)
  and measures E(h) = err(RK4_h) against DOP853; E(h)/E(h/2) near 16 confirms the fourth-order
  regime (asserted > 8), and E(h) also contains DOP853's own error. The tolerance is 10·E(h).
  Measured: E(h) = 1.1e-12 (paper) and 1.4e-12 (full), E(h)/E(h/2) ≈ 12 and 16; the FMU is at
  1.1e-12 and 1.4e-12. Design §2.6 also says the integrator is classical RK4 with inputs held
  over the step, so the FMU must equal this test's RK4 at h up to rounding: bound
  n·ε = 3000 steps × 2.2e-16 ≈ 6.7e-13 (measured ≈ 2e-15).
- Model Exchange: fmpy's CVode (BDF) at relative tolerance r = 1e-10 (absolute r·nominal),
  restarted at every input event. Its global error is estimated by a second run at r/100 =
  1e-12: E_ME = err between the two runs (measured ≈ 1e-7, about 1000·r after 300 restarts);
  the tolerance is 10·E_ME. The tight run must meet it too. Measured: E_ME = 1.2e-7 (paper),
  5.8e-8 (full); the FMU at 1e-10 is at 1.2e-7 and 6.0e-8, at 1e-12 at 1.6e-9 and 2.4e-9.
- Resolving power (checked in every run): the reference with one physics error injected (the
  gyroscopic sign flipped via I_M → −I_M; rotors 2 and 4 exchanged; Ixx and Iyy exchanged; the
  wind left out of the drag) differs from the true reference by more than 100× the tolerance,
  so none of those errors could hide in the FMU. By hand the comparison itself was seen to
  fail: flipping the sign of the gyroscopic term in `derivatives` (paper: both printed terms;
  full: h_r) made all four CS and ME comparisons fail with errors 0.78 (paper) and 1.34 (full)
  against tolerances of 1e-11 (CS) and 1e-6 (ME); in another trial, exchanging u2 and u4 in U2
  failed them with errors 2.0 and 1.5.
"""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from scipy.integrate import solve_ivp

STATES = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
          "roll_rate", "pitch_rate", "yaw_rate"]
INPUTS = ["motor.w1", "motor.w2", "motor.w3", "motor.w4", "wind.x", "wind.y", "wind.z"]

# Table 2 of the paper; the rotational drag and the motor range are design §2.4's defaults.
TABLE2 = {
    "plant.m": 0.468, "plant.l": 0.225, "plant.g": 9.81, "plant.i_m": 3.357e-5,
    "plant.k": 2.980e-6, "plant.b": 1.140e-7,
    "plant.ixx": 4.856e-3, "plant.iyy": 4.856e-3, "plant.izz": 8.801e-3,
    "plant.ax": 0.25, "plant.ay": 0.25, "plant.az": 0.25,
    "plant.a_roll": 5.567e-4, "plant.a_pitch": 5.567e-4, "plant.a_yaw": 6.354e-4,
    "plant.w_min": 100.0, "plant.w_max": 1000.0,
}
# The airframe compared: Table 2 with the symmetric pairs broken.
PARAMS = dict(TABLE2, **{"plant.iyy": 5.512e-3, "plant.ay": 0.31, "plant.az": 0.37,
                         "plant.a_pitch": 6.1e-4})
INITIAL = {"x": 0.0, "y": 0.0, "z": 5.0, "roll": 0.0, "pitch": 0.0, "yaw": 0.3,
           "vx": 0.5, "vy": 0.0, "vz": 0.0, "roll_rate": 0.2, "pitch_rate": 0.0,
           "yaw_rate": 0.0}

H = 0.01          # communication step = input hold (s)
STOP = 3.0        # s
N = round(STOP / H)
DT = 1e-3         # QuadPlant's CS RK4 step, sim.dt (s)
ME_RTOL = 1e-10
U4_SIGNS = (1.0, -1.0, 1.0, -1.0)           # Eq. 1: U4 = b (u1 − u2 + u3 − u4)
SPIN = tuple(-s for s in U4_SIGNS)          # rotor spin about body z (design §2.3)


def held_inputs():
    """(N, 7) motor speeds (rad/s) and wind (m/s) per held interval [t_k, t_k+1)."""
    rows = []
    for k in range(N):
        t = k * H
        base = 625.0 + 6.0 + 8.0 * math.sin(2 * math.pi * 0.3 * t)   # thrust, a little above hover
        yaw = 15.0 + 25.0 * math.sin(2 * math.pi * 0.4 * t)           # (u1 + u3) − (u2 + u4)
        pitch = 12.0 * math.cos(2 * math.pi * 1.1 * t)                # ω3 − ω1 = 2·pitch
        roll = 10.0 * math.cos(2 * math.pi * 0.7 * t + 0.5)           # ω4 − ω2 = 2·roll
        w = [base + yaw - pitch, base - yaw - roll, base + yaw + pitch, base - yaw + roll]
        wind = [2.0 + 0.5 * math.sin(t), -1.0 + 0.4 * math.cos(1.3 * t), 0.3 * math.cos(2 * t)]
        rows.append(w + wind)
    return np.array(rows)


def derivatives(s, u, p, model):
    """ds/dt of the 12 states for motor speeds u[0:4] and wind u[4:7] (module docstring)."""
    x, y, z, phi, th, psi, vx, vy, vz, dphi, dth, dpsi = s
    w1, w2, w3, w4, wx, wy, wz = u
    m, g, k, l, b, im = p["plant.m"], p["plant.g"], p["plant.k"], p["plant.l"], p["plant.b"], \
        p["plant.i_m"]
    ixx, iyy, izz = p["plant.ixx"], p["plant.iyy"], p["plant.izz"]
    # Eq. 1
    q1, q2, q3, q4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    u1 = k * (q1 + q2 + q3 + q4)
    tau_phi = l * k * (q4 - q2)
    tau_th = l * k * (q3 - q1)
    tau_psi = b * (U4_SIGNS[0] * q1 + U4_SIGNS[1] * q2 + U4_SIGNS[2] * q3 + U4_SIGNS[3] * q4)
    w_delta = w1 - w2 + w3 - w4
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), \
        math.cos(psi), math.sin(psi)
    # Translation on the air-relative velocity (design §2.1).
    ax = u1 / m * (cp * st * cf + sp * sf) - p["plant.ax"] * (vx - wx) / m
    ay = u1 / m * (sp * st * cf - cp * sf) - p["plant.ay"] * (vy - wy) / m
    az = u1 / m * (cf * ct) - g - p["plant.az"] * (vz - wz) / m
    if model == "paper":
        ddphi = ((iyy - izz) / ixx * dth * dpsi - im * w_delta / ixx * dth + tau_phi / ixx
                 - p["plant.a_roll"] * dphi / ixx)
        ddth = ((izz - ixx) / iyy * dpsi * dphi + im * w_delta / iyy * dphi + tau_th / iyy
                - p["plant.a_pitch"] * dth / iyy)
        ddpsi = (ixx - iyy) / izz * dth * dphi + tau_psi / izz - p["plant.a_yaw"] * dpsi / izz
    elif model == "full":
        # ν = W η̇
        nx = dphi - st * dpsi
        ny = cf * dth + sf * ct * dpsi
        nz = -sf * dth + cf * ct * dpsi
        hz = im * (SPIN[0] * w1 + SPIN[1] * w2 + SPIN[2] * w3 + SPIN[3] * w4)
        # I ν̇ = τ − D ν − ν × (I ν) − ν × (0, 0, hz)
        lx, ly, lz = ixx * nx, iyy * ny, izz * nz
        cx = ny * lz - nz * ly + ny * hz
        cy = nz * lx - nx * lz - nx * hz
        cz = nx * ly - ny * lx
        ndx = (tau_phi - p["plant.a_roll"] * nx - cx) / ixx
        ndy = (tau_th - p["plant.a_pitch"] * ny - cy) / iyy
        ndz = (tau_psi - p["plant.a_yaw"] * nz - cz) / izz
        # Ẇ η̇
        wdx = -ct * dth * dpsi
        wdy = -sf * dphi * dth + (cf * ct * dphi - sf * st * dth) * dpsi
        wdz = -cf * dphi * dth + (-sf * ct * dphi - cf * st * dth) * dpsi
        rx, ry, rz = ndx - wdx, ndy - wdy, ndz - wdz
        # W⁻¹ = [[1, sφ tθ, cφ tθ], [0, cφ, −sφ], [0, sφ/cθ, cφ/cθ]]
        tt = st / ct
        ddphi = rx + sf * tt * ry + cf * tt * rz
        ddth = cf * ry - sf * rz
        ddpsi = (sf * ry + cf * rz) / ct
    else:
        raise ValueError(model)
    return [vx, vy, vz, dphi, dth, dpsi, ax, ay, az, ddphi, ddth, ddpsi]


def check_kinematics():
    """W⁻¹ and Ẇ as written in `derivatives` against numpy: W⁻¹W = I and a central difference."""
    def w_mat(phi, th):
        return np.array([[1, 0, -math.sin(th)],
                         [0, math.cos(phi), math.sin(phi) * math.cos(th)],
                         [0, -math.sin(phi), math.cos(phi) * math.cos(th)]])
    phi, th, dphi, dth, dpsi = 0.4, -0.3, 0.7, -1.1, 0.9
    sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
    w_inv = np.array([[1, sf * st / ct, cf * st / ct], [0, cf, -sf], [0, sf / ct, cf / ct]])
    assert np.allclose(w_inv @ w_mat(phi, th), np.eye(3), rtol=0, atol=1e-14)
    e = 1e-6
    w_dot = (w_mat(phi + e * dphi, th + e * dth) - w_mat(phi - e * dphi, th - e * dth)) / (2 * e)
    want = w_dot @ np.array([dphi, dth, dpsi])
    got = [-ct * dth * dpsi,
           -sf * dphi * dth + (cf * ct * dphi - sf * st * dth) * dpsi,
           -cf * dphi * dth + (-sf * ct * dphi - cf * st * dth) * dpsi]
    assert np.allclose(got, want, rtol=0, atol=1e-9)


def initial_state():
    return [INITIAL[s] for s in STATES]


def reference(model, p, u):
    """DOP853 at rtol = atol = 1e-12, one solve per held interval: (N + 1, 12)."""
    s = initial_state()
    out = [s]
    for k in range(N):
        uk = u[k].tolist()
        sol = solve_ivp(lambda t, y: derivatives(y.tolist(), uk, p, model), (k * H, (k + 1) * H),
                        s, method="DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success, sol.message
        s = sol.y[:, -1].tolist()
        out.append(s)
    return np.array(out)


def rk4(model, p, u, h):
    """Classical RK4 at step h over the same held intervals: (N + 1, 12)."""
    steps = round(H / h)
    assert abs(steps * h - H) < 1e-15
    s = initial_state()
    out = [s]
    for k in range(N):
        uk = u[k].tolist()

        def f(y):
            return derivatives(y, uk, p, model)
        for _ in range(steps):
            k1 = f(s)
            k2 = f([a + h / 2 * b for a, b in zip(s, k1)])
            k3 = f([a + h / 2 * b for a, b in zip(s, k2)])
            k4 = f([a + h * b for a, b in zip(s, k3)])
            s = [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
        out.append(s)
    return np.array(out)


def input_signal(u):
    """fmpy's signal for the held inputs: u_k on [t_k, t_k+1], duplicated rows at each t_k."""
    rows = []
    for k in range(N):
        rows.append((k * H, *u[k]))
        rows.append(((k + 1) * H, *u[k]))
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in INPUTS])


def run_fmu(path, model, u, fmi_type, rtol=None):
    md = read_model_description(path)
    names = {v.name for v in md.modelVariables}
    start = dict(PARAMS)
    start.update({f"initial.{s}": v for s, v in INITIAL.items()})
    start.update({"plant.model": model, "plant.ground_contact": False, "sim.dt": DT})
    if "plant.tau_m" in names:
        start["plant.tau_m"] = 0.0
    missing = set(start) - names
    assert not missing, f"QuadPlant lacks {missing}"
    kwargs = dict(stop_time=STOP, output_interval=H, start_values=start, input=input_signal(u),
                  output=STATES)
    if fmi_type == "ModelExchange":
        kwargs.update(fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                      record_events=False)
    else:
        kwargs.update(fmi_type="CoSimulation")
    res = simulate_fmu(path, **kwargs)
    assert len(res) == N + 1, len(res)
    assert np.allclose(res["time"], np.arange(N + 1) * H, rtol=0, atol=1e-12)
    return np.stack([res[s] for s in STATES], axis=1)


# One physics error each, injected through parameters and inputs only (derivatives untouched).
def _gyro_flipped(p, u):
    return dict(p, **{"plant.i_m": -p["plant.i_m"]}), u


def _rotors_2_4_exchanged(p, u):
    return p, u[:, [0, 3, 2, 1, 4, 5, 6]]


def _ixx_iyy_exchanged(p, u):
    return dict(p, **{"plant.ixx": p["plant.iyy"], "plant.iyy": p["plant.ixx"]}), u


def _no_wind(p, u):
    v = u.copy()
    v[:, 4:] = 0.0
    return p, v


MUTATIONS = [_gyro_flipped, _rotors_2_4_exchanged, _ixx_iyy_exchanged, _no_wind]


class Case:
    def __init__(self, model):
        check_kinematics()
        self.model = model
        self.u = held_inputs()
        assert self.u[:, :4].min() > PARAMS["plant.w_min"]
        assert self.u[:, :4].max() < PARAMS["plant.w_max"]
        self.ref = reference(model, PARAMS, self.u)
        self.scale = np.maximum(1.0, np.abs(self.ref).max(axis=0))
        self._rk4 = {}

    def err(self, x):
        """Per-state max over time of |x − REF| / scale (12 numbers)."""
        return (np.abs(x - self.ref) / self.scale).max(axis=0)

    def rk4(self, h, mutation=None):
        key = (h, mutation)
        if key not in self._rk4:
            p, u = (PARAMS, self.u) if mutation is None else mutation(PARAMS, self.u)
            self._rk4[key] = rk4(self.model, p, u, h)
        return self._rk4[key]

    def check_resolving_power(self, tol):
        for mutation in MUTATIONS:
            d = self.err(self.rk4(DT, mutation)).max()
            assert d > 100 * tol, (mutation.__name__, d, tol)


_CASES = {}


@pytest.fixture(scope="module", params=["paper", "full"])
def case(request):
    if request.param not in _CASES:
        _CASES[request.param] = Case(request.param)
    return _CASES[request.param]


def test_the_manoeuvre_moves_every_angle_and_stays_airborne(case):
    """Oracle: the reference trajectory itself (the premise of the comparisons below)."""
    ptp = np.ptp(case.ref, axis=0)
    assert ptp[STATES.index("roll")] > 0.3 and ptp[STATES.index("pitch")] > 0.3, ptp
    assert ptp[STATES.index("yaw")] > 1.0, ptp
    assert ptp[STATES.index("x")] > 0.5 and ptp[STATES.index("y")] > 0.5, ptp
    assert case.ref[:, STATES.index("z")].min() > 1.0
    assert np.abs(case.ref[:, STATES.index("pitch")]).max() < 1.0  # far from θ = ±90°


def test_co_simulation_matches_the_reference(plant, case):
    """Oracle: the paper's / design's equations integrated by scipy DOP853 (module docstring);
    tolerance 10× the measured RK4 error at the FMU's 1 ms step."""
    e_h = case.err(case.rk4(DT)).max()
    e_h2 = case.err(case.rk4(DT / 2)).max()
    assert e_h / e_h2 > 8.0, (e_h, e_h2)  # fourth order: 16
    tol = 10.0 * e_h
    case.check_resolving_power(tol)
    cs = run_fmu(plant, case.model, case.u, "CoSimulation")
    err = case.err(cs)
    worst = err.max()
    print(f"\n{case.model} CS: RK4 error E(h) = {e_h:.3e}, E(h/2) = {e_h2:.3e}, "
          f"tolerance {tol:.3e}, FMU max error {worst:.3e} ({STATES[int(err.argmax())]})")
    assert worst < tol, dict(zip(STATES, err))
    # The documented integrator (design §2.6): RK4 at sim.dt with the inputs held.
    same_method = (np.abs(cs - case.rk4(DT)) / case.scale).max()
    assert same_method < N * round(H / DT) * np.finfo(float).eps, same_method


def test_model_exchange_with_cvode_matches_the_reference(plant, case):
    """Oracle: as for CS. Tolerance 10× CVode's global error at rtol 1e-10, estimated from a
    second run at 1e-12."""
    me = run_fmu(plant, case.model, case.u, "ModelExchange", rtol=ME_RTOL)
    tight = run_fmu(plant, case.model, case.u, "ModelExchange", rtol=ME_RTOL / 100)
    e_me = (np.abs(me - tight) / case.scale).max()
    tol = 10.0 * e_me
    case.check_resolving_power(tol)
    err = case.err(me)
    worst = err.max()
    worst_tight = case.err(tight).max()
    print(f"\n{case.model} ME: CVode error estimate {e_me:.3e}, tolerance {tol:.3e}, "
          f"FMU max error {worst:.3e} ({STATES[int(err.argmax())]}), at 1e-12 {worst_tight:.3e}")
    assert worst < tol, dict(zip(STATES, err))
    assert worst_tight < tol, worst_tight


def test_plant_parameter_defaults_are_table_2(plant):
    """Oracle: the paper's Table 2 (and design §2.4 for what Table 2 leaves open)."""
    md = read_model_description(plant)
    starts = {v.name: v.start for v in md.modelVariables}
    for name, value in TABLE2.items():
        assert float(starts[name]) == pytest.approx(value, rel=1e-12), name
    assert starts["plant.model"] == "paper"
    assert starts["plant.ground_contact"] in ("false", False)
    hover = math.sqrt(TABLE2["plant.m"] * TABLE2["plant.g"] / (4 * TABLE2["plant.k"]))
    for i in range(1, 5):
        assert float(starts[f"motor.w{i}"]) == pytest.approx(hover, rel=1e-12)
