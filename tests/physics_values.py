#!/usr/bin/env python3
"""physics_values.py -- the hand values of tests/test_physics.c, computed
from docs/model.md's formulas and Table 1 (docs/model.md 8) alone, with no sidetrack code.
Run it to re-derive every literal of test_physics.c:  python3 tests/physics_values.py
"""
from math import pi, sqrt, tan, atan, tanh, sin, cos, radians

# Table 1 / docs/model.md 8 defaults, SI
L1, L2, L3 = 0.640, 0.320, 0.320
Do, Di = 0.2159, 0.0861
d_mill, e = 0.18415, 0.008
E, G, rho = 2.1e11, 7.7e10, 7800.0
Dc, D, wall = 0.2445, 0.24448, 0.01384
alpha, F_ob = radians(2.0), 200e3
W0, theta, phi_t0 = 30e3, 3.14, radians(10.0)
k_p, c_p, mu_r, v_s = 1e8, 5e3, 0.1, 1e-4
k_c, mu_e, mu_d, eps, tau = 2.5e7, 0.35, 0.1, 0.5, 1.0
zeta, s0, n_b, c1, c2 = 0.1, 1e-3, 3, 1.35e-8, 1.9e-4
c_a, c_b, c_t, g = 5e3, 5e3, 100.0, 9.81

# docs/model.md 1
A_s = pi / 4 * (Do**2 - Di**2)
I = pi / 64 * (Do**4 - Di**4)
Ip = 2 * I
mA, mB, mC = rho * A_s * (L1 + L2) / 2, rho * A_s * (L2 + L3) / 2, rho * A_s * L3 / 2
jr = (Do**2 + Di**2) / 8
JA, JB, JC = mA * jr, mB * jr, mC * jr
# docs/model.md 3, 4, 7
beta = (Dc - Do) / 2
r = Do / 2
ROP = c1 * W0 * sqrt(theta) + c2
v0 = ROP
delta_c = 2 * pi * ROP / theta
window_length = (d_mill + wall) / tan(alpha)
milling_time = window_length / ROP

def f(w):  # Eq. 58
    return (2 / pi) * atan(eps * w) * ((mu_e - mu_d) / (1 + tau * abs(w)) + mu_d)

def contact(x, y, xd, yd, phid):  # docs/model.md 3
    rh = sqrt(x * x + y * y)
    dl = rh - beta
    if dl <= 0:
        return (0.0,) * 5
    nx, ny = x / rh, y / rh
    tx, ty = -ny, nx
    vn = xd * nx + yd * ny
    vr = xd * tx + yd * ty + r * phid
    Fn = max(0.0, k_p * dl + c_p * vn)
    Ft = mu_r * (tanh(2 * vr) + 2 * vr / (1 + 4 * vr * vr)) * Fn
    return (-Fn * nx - Ft * tx, -Fn * ny - Ft * ty, Fn, Ft, Ft * r)

P = lambda name, v: print("%-28s %.17g" % (name, v))
for n, v in [("A_s", A_s), ("I", I), ("m_A", mA), ("m_B", mB), ("m_C", mC), ("J_A", JA), ("J_B", JB),
             ("J_C", JC), ("beta", beta), ("ROP", ROP), ("ROP m/h", ROP * 3600), ("delta_c", delta_c),
             ("window_length", window_length), ("milling_time s", milling_time),
             ("milling_time h", milling_time / 3600), ("f(theta)", f(theta)), ("f(1e3)", f(1e3)),
             ("f(-1e3)", f(-1e3)), ("f(1e-6)/1e-6", f(1e-6) / 1e-6)]:
    P(n, v)

# contact case 1: n = (0.6, 0.8), delta = 1 mm, approaching at v_n = -0.1 m/s
rh = beta + 1e-3
c = contact(0.6 * rh, 0.8 * rh, 0.1, -0.2, theta)
for n, v in zip(("c1 Fx", "c1 Fy", "c1 Fn", "c1 Ft", "c1 T"), c):
    P(n, v)

# stage-1 static axial state (docs/model.md 5): K_ax z_s = f_s, top held at 0
ka = [E * A_s / l for l in (L1, L2, L3)]
m = [mA, mB, mC]
fs = [mi * g - c_a * v0 for mi in m]
fs[2] -= W0 + F_ob * sin(alpha)
# 3x3 tridiagonal solve by Cramer's rule (independent of the code's Thomas sweep)
K = [[ka[0] + ka[1], -ka[1], 0], [-ka[1], ka[1] + ka[2], -ka[2]], [0, -ka[2], ka[2]]]
def det3(M):
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
            + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))
dK = det3(K)
zs = []
for j in range(3):
    Mj = [row[:] for row in K]
    for i in range(3):
        Mj[i][j] = fs[i]
    zs.append(det3(Mj) / dK)
zr0 = zs[2] - W0 / k_c
for i in range(3):
    P("zs[%d]" % i, zs[i])
P("zr0", zr0)

# bit at t = 0.01 s, z_tip = zs_C + v0 t + 0.3 mm, phi_tip = 0.2 rad, phi_tip' = 2 rad/s
t, ztip, ph, phd = 0.01, zs[2] + v0 * 0.01 + 3e-4, 0.2, 2.0
pen = ztip - (zr0 + v0 * t) - s0 * sin(n_b * ph)
Wb = k_c * pen if pen > 0 else 0.0
Tb = Wb * ((2 / 3) * r * f(phd) + zeta * sqrt(r * delta_c))
P("bit pen", pen); P("bit W_b", Wb); P("bit T_b", Tb)
P("T_b(0) at W0, theta", W0 * ((2 / 3) * r * f(theta) + zeta * sqrt(r * delta_c)))

# stage-1 RHS at one state with every force on (docs/model.md 2): node A in contact
# lateral stiffness (docs/model.md 2, pinned-pinned beam flexibility, span S = L)
S = L1 + L2 + L3
EI = E * I
def flex(a, b):
    a, b = min(a, b), max(a, b)
    return (S - b) * a * (S * S - (S - b) ** 2 - a * a) / (6 * EI * S)
za, zb = L1, L1 + L2
F = [[flex(za, za), flex(za, zb)], [flex(zb, za), flex(zb, zb)]]
dF = F[0][0] * F[1][1] - F[0][1] * F[1][0]
Kl = [[F[1][1] / dF, -F[0][1] / dF], [-F[1][0] / dF, F[0][0] / dF]]
P("Klat00 L^3/EI", Kl[0][0] * S**3 / EI); P("Klat01 L^3/EI", Kl[0][1] * S**3 / EI)
P("Klat11 L^3/EI", Kl[1][1] * S**3 / EI)
kt = [G * Ip / l for l in (L1, L2, L3)]
t = 0.003
q = [0.9 * rh, -0.4359 * rh, 2e-3, 1e-3,   # x_A y_A x_B y_B (A outside beta)
     zs[0] + 1e-5, zs[1] - 2e-5, zs[2] + 3e-4,  # z_A z_B z_C
     0.1, 0.15, 0.2]                        # phi_A phi_B phi_C
v = [0.05, 0.02, -0.03, 0.04, 2e-4, -3e-4, 1e-3, 5.0, 4.0, 2.0]
ztop, phitop = v0 * t, phi_t0 + theta * t
acc = [0.0] * 10
Fz_extra = [0.0] * 3
Tq_extra = [0.0] * 3
J = [JA, JB, JC]
for i in range(2):
    x, y, xd, yd = q[2 * i], q[2 * i + 1], v[2 * i], v[2 * i + 1]
    phi, phid = q[7 + i], v[7 + i]
    Fx = -c_b * xd - Kl[i][0] * q[0] - Kl[i][1] * q[2]
    Fy = -c_b * yd - Kl[i][0] * q[1] - Kl[i][1] * q[3]
    cx, cy, cn, ct, cT = contact(x, y, xd, yd, phid)
    Fx += cx; Fy += cy
    if cn > 0:
        Fz_extra[i] -= tanh(v[4 + i] / v_s) * mu_r * cn
        Tq_extra[i] -= cT
    fu = m[i] * e * phid * phid
    Fx += fu * cos(phi); Fy += fu * sin(phi)
    acc[2 * i] = Fx / m[i]; acc[2 * i + 1] = Fy / m[i]
    if i == 0:
        P("rhs contact Fn_A", cn); P("rhs contact Ft_A", ct)
pen = q[6] - (zr0 + v0 * t) - s0 * sin(n_b * q[9])
Wb = k_c * pen if pen > 0 else 0.0
Tb = Wb * ((2 / 3) * r * f(v[9]) + zeta * sqrt(r * delta_c))
Fz_extra[2] -= Wb + F_ob * sin(alpha)
Tq_extra[2] -= Tb
zprev, pprev = ztop, phitop
for k in range(3):
    zk, pk = q[4 + k], q[7 + k]
    Fz = m[k] * g - c_a * v[4 + k] - ka[k] * (zk - zprev)
    Tq = -c_t * v[7 + k] - kt[k] * (pk - pprev)
    if k < 2:
        Fz += ka[k + 1] * (q[5 + k] - zk)
        Tq += kt[k + 1] * (q[8 + k] - pk)
    acc[4 + k] = (Fz + Fz_extra[k]) / m[k]
    acc[7 + k] = (Tq + Tq_extra[k]) / J[k]
    zprev, pprev = zk, pk
print("rhs state q:", ", ".join("%.17g" % a for a in q))
print("rhs accelerations:")
for a in acc:
    print("  %.17g," % a)

# stage 3, bit off, no damping: one torsional oscillator (node A carries all)
J3 = JA + JB + JC
om = sqrt(G * Ip / L1 / J3)
P("stage3 omega", om); P("stage3 half period", pi / om)
P("stage3 stick_slip", phi_t0 * om / theta)
