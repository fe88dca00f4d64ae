"""Independent reference for the 1-D Brusselator (t2t_solve::problems::brusselator1d).

Integrates the same ODE with scipy's Radau (5th-order implicit Runge-Kutta, a different method
family than BDF) at rtol 1e-12, atol 1e-14 and writes y(10) for N = 20 to
brusselator_n20_t10.txt (one value per line, interleaved u1, v1, u2, ...).
Run: python3 brusselator_reference.py
"""
import numpy as np
from scipy.integrate import solve_ivp

N = 20
c = 0.02 * (N + 1) ** 2


def f(t, y):
    u = y[0::2]
    v = y[1::2]
    ue = np.concatenate(([1.0], u, [1.0]))
    ve = np.concatenate(([3.0], v, [3.0]))
    du = 1.0 + u * u * v - 4.0 * u + c * (ue[:-2] - 2 * u + ue[2:])
    dv = 3.0 * u - u * u * v + c * (ve[:-2] - 2 * v + ve[2:])
    out = np.empty_like(y)
    out[0::2] = du
    out[1::2] = dv
    return out


x = np.arange(1, N + 1) / (N + 1)
y0 = np.empty(2 * N)
y0[0::2] = 1.0 + np.sin(2 * np.pi * x)
y0[1::2] = 3.0
sol = solve_ivp(f, (0.0, 10.0), y0, method="Radau", rtol=1e-12, atol=1e-14)
assert sol.success, sol.message
with open("brusselator_n20_t10.txt", "w") as fh:
    for v in sol.y[:, -1]:
        fh.write(f"{v:.17e}\n")
sol2 = solve_ivp(f, (0.0, 10.0), y0, method="Radau", rtol=1e-11, atol=1e-13)
print("self-consistency (rtol 1e-11 vs 1e-12):", np.max(np.abs(sol2.y[:, -1] - sol.y[:, -1])))
