"""Reference solution for tests/fluid_validation.rs (k_epsilon_open_channel_...): the standard
k-epsilon closure (C_mu 0.09, C_1 1.44, C_2 1.92, sigma_k 1.0, sigma_eps 1.3) in a clear open
channel (no-slip floor, free-slip lid at h = 20 mm, driven by a = 0.2 m/s^2), solved on 400
finite volumes stretched geometrically from the floor (ratio 1.02, first cell 1.3 um), by
implicit time steps to the steady state. The floor's first cell takes the log law's local
equilibrium k = u*^2/sqrt(C_mu), eps = u*^3/(kappa z_1) with u* from the floor's stress; zero
flux of k and eps under the lid. Independent of the program (numpy only):

    python3 scripts/k_epsilon_channel_reference.py

prints nu_t / (kappa u* z (1 - z/h)) and k / (u*^2 (1 - z/h) / sqrt(C_mu)) at the heights the
test reads (2026-12-24: 0.876/0.955, 0.823/0.963, 0.843/1.015 at 2.75, 5.25 and 10.25 mm).
"""
import numpy as np

H, ACCELERATION, NU = 0.02, 0.2, 1e-6
C_MU, C_1, C_2, SIGMA_K, SIGMA_EPS = 0.09, 1.44, 1.92, 1.0, 1.3
KAPPA = np.sqrt(SIGMA_EPS * np.sqrt(C_MU) * (C_2 - C_1))
CELLS, RATIO, DT, STEPS = 400, 1.02, 2e-3, 30000


def solve(lower, diagonal, upper, rhs):
    """Thomas algorithm."""
    n = len(diagonal)
    c, d = np.zeros(n), np.zeros(n)
    for i in range(n):
        pivot = diagonal[i] - (lower[i] * c[i - 1] if i else 0.0)
        c[i] = upper[i] / pivot
        d[i] = (rhs[i] - (lower[i] * d[i - 1] if i else 0.0)) / pivot
    x = np.zeros(n)
    x[-1] = d[-1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


def diffusion(face_diffusivity, dz, distance):
    """Implicit diffusion rows (1/dt on the diagonal), zero flux at both ends."""
    lower, upper, diagonal = np.zeros(CELLS), np.zeros(CELLS), np.full(CELLS, 1.0 / DT)
    for i in range(CELLS - 1):
        c = face_diffusivity[i] / distance[i]
        diagonal[i] += c / dz[i]
        upper[i] -= c / dz[i]
        diagonal[i + 1] += c / dz[i + 1]
        lower[i + 1] -= c / dz[i + 1]
    return lower, diagonal, upper


first = H * (RATIO - 1) / (RATIO**CELLS - 1)
faces = np.concatenate([[0.0], np.cumsum(first * RATIO ** np.arange(CELLS))])
z, dz = 0.5 * (faces[1:] + faces[:-1]), np.diff(faces)
distance = z[1:] - z[:-1]
friction_velocity = np.sqrt(ACCELERATION * H)
u = np.zeros(CELLS)
k, eps = np.full(CELLS, 1e-3), np.full(CELLS, 1e-3)
for _ in range(STEPS):
    nu_t = C_MU * k**2 / eps
    total = NU + nu_t
    face = 0.5 * (total[1:] + total[:-1])
    lower, diagonal, upper = diffusion(face, dz, distance)
    diagonal[0] += total[0] / z[0] / dz[0]
    u = solve(lower, diagonal, upper, u / DT + ACCELERATION)
    stress = np.zeros(CELLS + 1)
    stress[1:CELLS] = face * (u[1:] - u[:-1]) / distance
    stress[0] = total[0] * u[0] / z[0]
    production = nu_t * (0.5 * (stress[1:] + stress[:-1]) / total) ** 2
    wall = np.sqrt(stress[0])
    new = {}
    for name, sigma in (("k", SIGMA_K), ("eps", SIGMA_EPS)):
        d = NU + nu_t / sigma
        lower, diagonal, upper = diffusion(0.5 * (d[1:] + d[:-1]), dz, distance)
        if name == "k":
            diagonal += eps / k
            rhs = k / DT + production
            value = wall**2 / np.sqrt(C_MU)
        else:
            diagonal += C_2 * eps / k
            rhs = eps / DT + C_1 * eps / k * production
            value = wall**3 / (KAPPA * z[0])
        diagonal[0], upper[0], rhs[0] = 1.0, 0.0, value
        new[name] = solve(lower, diagonal, upper, rhs)
    k, eps = np.maximum(new["k"], 1e-14), np.maximum(new["eps"], 1e-16)
nu_t = C_MU * k**2 / eps
print(f"floor u* {wall:.6f} m/s (momentum balance {friction_velocity:.6f})")
for height in (2.75e-3, 5.25e-3, 10.25e-3):
    nu = np.interp(height, z, nu_t)
    kk = np.interp(height, z, k)
    parabola = KAPPA * friction_velocity * height * (1 - height / H)
    equilibrium = friction_velocity**2 * (1 - height / H) / np.sqrt(C_MU)
    print(f"z {1e3 * height:.2f} mm: nu_t / parabola {nu / parabola:.3f}, k / equilibrium {kk / equilibrium:.3f}")
