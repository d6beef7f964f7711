#!/usr/bin/python3
"""milling_ref.py -- an independent reference implementation of the window-milling
model (docs/model.md section 9, with sections 1-5 and 7 that it builds on), written from
the model specification alone (docs/model.md) (no sidetrack C source was read).

Runs with Debian's python3 and its packages python3-numpy and python3-scipy
(apt-get install -y python3-numpy python3-scipy); use /usr/bin/python3, not a pyenv one.

Usage:
  /usr/bin/python3 milling_ref.py [--set key=value ...] [--duration S] [--settle S]
                   [--stages 1,2,3] [--rtol R] [--atol A] [--method Radau|BDF|LSODA]
                   [--grid DT] [--json out.json]
Values of --set are SI numbers (m, rad, N, Pa, s, kg), or "auto" for
simulation.settle_time / stage3.wob / stage3.torque.

Method: each stage is integrated with scipy.integrate.solve_ivp (Radau IIA order 5 by
default, finite-difference Jacobian, dense_output=True, rtol 1e-9 by default with the scaled
atol vector of Stage.atol_vector, max_step 2e-4 s).  The max step matters: Radau is
L-stable and, with steps of 1e-2 s that its error control allows, damps numerically any
oscillation of the tool's torsional modes, also one that the model makes unstable.  The
tool's first torsional mode (the tool against segment 1, 3750 rad/s = 600 Hz, damped only by
c_seg on segment 1) is unstable while the bit's weakening -W_b (2/3) r f'(w) exceeds about
c_seg: at 60 kN and 1.5 rad/s, during the slip phase (W_b 75-85 kN, w 0.4-1.2 rad/s), growth
rate up to 72 /s (selfcheck.py).  With h <= 2e-4 s (h w = 0.75) Radau damps that mode by
0.35 /s only, so it grows as the model says.  The state is written as
deviations from the steady motion of docs/model.md 9.4 (z_i = z_s,i + v0 t + u_i,
phi_i = phi_i(0) + theta t + psi_i; lateral x, y absolute), which is an exact change of
variables and keeps every component O(its oscillation).  Two quadrature states carry
int x_tip dt and int W_b dt, so the means over [t_s, T] are exact to solver tolerance.
Extrema over [t_s, T] (and min/max tip speed, |T_b|, radius, drive torque) are taken on a
uniform grid of the dense output (default 2e-5 s) and each of the best grid candidates is
refined with a bounded Brent search (scipy.optimize.minimize_scalar) on the dense output
between its grid neighbours; the end points t_s and T are candidates too.
"""
import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

# ---------------------------------------------------------------- parameters
# docs/model.md 8 defaults (SI), then the new keys of docs/model.md 9.1
DEFAULTS = {
    "tool.L1": 0.640, "tool.L2": 0.320, "tool.L3": 0.320,
    "tool.outer_diameter": 0.2159, "tool.inner_diameter": 0.0861,
    "tool.window_mill_diameter": 0.18415, "tool.eccentricity": 0.008,
    "tool.unbalanced_mass": 10.0,
    "material.youngs_modulus": 2.1e11, "material.shear_modulus": 7.7e10,
    "material.density": 7800.0,
    "casing.inner_diameter": 0.2445, "casing.diameter": 0.24448,
    "casing.wall_thickness": 0.01384,
    "whipstock.angle": math.radians(2.0), "whipstock.support_force": 200e3,
    "operation.wob": 30e3, "operation.speed": 3.14,
    "operation.initial_twist": math.radians(10.0),
    "contact.stiffness": 1e8, "contact.damping": 5e3, "contact.friction": 0.1,
    "contact.axial_slip_velocity": 1e-4,
    "bit.stiffness": 2.5e7, "bit.static_friction": 0.35, "bit.dynamic_friction": 0.1,
    "bit.steepness": 0.5, "bit.decay": 1.0, "bit.cutting_coefficient": 0.1,
    "bit.surface_amplitude": 1e-3, "bit.lobes": 3.0,
    "bit.rop_c1": 1.35e-8, "bit.rop_c2": 1.9e-4,
    "damping.axial": 5e3, "damping.lateral": 5e3, "damping.torsional": 100.0,
    "stage3.lateral_force": 23.3e3, "stage3.wob": "auto", "stage3.torque": "auto",
    "simulation.duration": 0.2, "simulation.gravity": 9.81,
    # docs/model.md 9.1
    "drive.string_stiffness": 457.0, "drive.string_inertia": 117.0,
    "drive.string_damping": 20.0,
    "whipstock.face_stiffness": 1e9, "whipstock.face_damping": 5e3,
    "whipstock.face_friction": 0.1, "whipstock.slip_velocity": 1e-4,
    "bit.side_share": 0.5, "bit.radial_ratio": 0.4,
    "damping.torsional_segment": 0.0, "simulation.settle_time": "auto",
}
# docs/model.md 9.1: the milling preset changes these defaults
MILLING_PRESET = {
    "simulation.duration": 20.0, "bit.steepness": 20.0,
    "damping.torsional": 5.0, "damping.torsional_segment": 400.0,
}
# keys accepted (and ignored) so that one --set list can feed both programs
IGNORED = {"simulation.model", "simulation.method", "simulation.rtol", "simulation.atol",
           "simulation.max_steps", "simulation.output_step", "simulation.max_wall_time",
           "simulation.lateral_stiffness"}


ATOL_SCALE = 1.0


def make_params(overrides):
    p = dict(DEFAULTS)
    p.update(MILLING_PRESET)
    for k, v in overrides.items():
        if k in IGNORED:
            if k == "simulation.model" and v != "milling":
                raise SystemExit("milling_ref.py implements simulation.model = milling only")
            if k == "simulation.lateral_stiffness" and v != "beam":
                raise SystemExit("lateral_stiffness = paper is refused with the milling model")
            continue
        if k not in p:
            raise SystemExit("unknown key %s" % k)
        if isinstance(v, str) and v == "auto":
            p[k] = "auto"
        else:
            p[k] = float(v)
    return p


# ---------------------------------------------------------------- the model
class Model:
    """Everything derived from the parameters that all stages share (docs/model.md 1, 4, 7)."""

    def __init__(self, p):
        self.p = p
        self.L1, self.L2, self.L3 = p["tool.L1"], p["tool.L2"], p["tool.L3"]
        self.L = self.L1 + self.L2 + self.L3
        Do, Di = p["tool.outer_diameter"], p["tool.inner_diameter"]
        self.Do, self.r = Do, Do / 2
        self.As = math.pi / 4 * (Do ** 2 - Di ** 2)
        self.I = math.pi / 64 * (Do ** 4 - Di ** 4)
        self.Ip = 2 * self.I
        self.E, self.G = p["material.youngs_modulus"], p["material.shear_modulus"]
        self.EI = self.E * self.I
        rho = p["material.density"]
        self.mA = rho * self.As * (self.L1 + self.L2) / 2
        self.mB = rho * self.As * (self.L2 + self.L3) / 2
        self.mC = rho * self.As * self.L3 / 2
        jr = (Do ** 2 + Di ** 2) / 8
        self.JA, self.JB, self.JC = self.mA * jr, self.mB * jr, self.mC * jr
        self.beta = (p["casing.inner_diameter"] - Do) / 2
        self.W0, self.theta = p["operation.wob"], p["operation.speed"]
        self.ROP = p["bit.rop_c1"] * self.W0 * math.sqrt(self.theta) + p["bit.rop_c2"]
        self.v0 = self.ROP
        self.delta_c = 2 * math.pi * self.ROP / self.theta
        self.cut = p["bit.cutting_coefficient"] * math.sqrt(self.r * self.delta_c)

    def f(self, w):  # Eq. 58
        p = self.p
        return (2 / math.pi) * math.atan(p["bit.steepness"] * w) * (
            (p["bit.static_friction"] - p["bit.dynamic_friction"]) / (1 + p["bit.decay"] * abs(w))
            + p["bit.dynamic_friction"])

    def f_vec(self, w):
        p = self.p
        return (2 / np.pi) * np.arctan(p["bit.steepness"] * w) * (
            (p["bit.static_friction"] - p["bit.dynamic_friction"]) / (1 + p["bit.decay"] * np.abs(w))
            + p["bit.dynamic_friction"])

    def bit_torque_factor(self, w):  # T_b / W_b, Eq. 55
        return (2.0 / 3.0) * self.r * self.f(w) + self.cut

    # docs/model.md 7
    def window(self):
        p = self.p
        D, d, dl = p["casing.diameter"], p["tool.window_mill_diameter"], p["casing.wall_thickness"]

        def W(x):
            s = (D - d) / 2 + x
            a = (D * D + d * d) / 8 - s * s / 4 - (D * D - d * d) ** 2 / (64 * s * s)
            return 2 * math.sqrt(a) if a > 0 else 0.0
        xs = np.linspace(0, d + dl, 20001)
        ws = np.array([W(x) for x in xs])
        i = int(np.argmax(ws))
        lo, hi = xs[max(i - 1, 0)], xs[min(i + 1, len(xs) - 1)]
        res = minimize_scalar(lambda x: -W(x), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-14})
        ideal = max(ws[i], -res.fun)
        alpha = p["whipstock.angle"]
        wl = (d + dl) / math.tan(alpha)
        return ideal, wl, wl / self.ROP


def clamped_free_klat(EI, zs):
    """docs/model.md 9.2: flexibility f(a,b) = a^2 (3b - a)/(6EI), a <= b; K = F^-1."""
    n = len(zs)
    F = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            a, b = min(zs[i], zs[j]), max(zs[i], zs[j])
            F[i, j] = a * a * (3 * b - a) / (6 * EI)
    return np.linalg.inv(F)


class Stage:
    def __init__(self, model, k):
        m, p = model, model.p
        self.m, self.p, self.k = m, p, k
        L1, L2, L3 = m.L1, m.L2, m.L3
        if k == 1:
            self.seg = [L1, L2, L3]
            self.mass = [m.mA, m.mB, m.mC]
            self.J = [m.JA, m.JB, m.JC]
            self.free = [0, 1]
            self.latz = [L1, L1 + L2, L1 + L2 + L3]
        elif k == 2:
            self.seg = [L1, L2]
            self.mass = [m.mA, m.mB + m.mC]
            self.J = [m.JA, m.JB + m.JC]
            self.free = [0]
            self.latz = [L1, L1 + L2]
        else:
            self.seg = [L1]
            self.mass = [m.mA + m.mB + m.mC]
            self.J = [m.JA + m.JB + m.JC]
            self.free = []
            self.latz = []
        n = self.n = len(self.seg)           # chain nodes 1..n (index 0..n-1), tip last
        self.nl = len(self.latz)              # lateral nodes: free ones, then the tip
        self.ka = np.array([m.E * m.As / l for l in self.seg])
        self.kt = np.array([m.G * m.Ip / l for l in self.seg])
        self.mass = np.array(self.mass)
        self.J = np.array(self.J)
        g = p["simulation.gravity"]
        ca, ct = p["damping.axial"], p["damping.torsional"]
        W0, th, v0 = m.W0, m.theta, m.v0
        alpha, Fob = p["whipstock.angle"], p["whipstock.support_force"]
        # axial steady state (docs/model.md 5): K_ax z_s = f_s, top held at 0
        K = np.zeros((n, n))
        for j in range(n):
            K[j, j] += self.ka[j]
            if j + 1 < n:
                K[j, j] += self.ka[j + 1]
                K[j, j + 1] -= self.ka[j + 1]
                K[j + 1, j] -= self.ka[j + 1]
        fs = self.mass * g - ca * v0
        fs[-1] -= W0 + Fob * math.sin(alpha)
        self.zs = np.linalg.solve(K, fs)
        self.zr0 = self.zs[-1] - W0 / p["bit.stiffness"]
        # steady torsion (docs/model.md 9.4)
        r = m.r
        self.Tb0 = W0 * m.bit_torque_factor(th)
        if k < 3:
            self.N0 = Fob * math.cos(alpha)
            self.Ff0 = p["whipstock.face_friction"] * self.N0 * math.tanh(r * th / p["whipstock.slip_velocity"])
        else:
            self.N0 = 0.0
            self.Ff0 = 0.0
        Ttip0 = self.Tb0 + r * self.Ff0
        # spring j (1..n) between node j-1 and node j carries T_j
        self.Tspring = np.array([Ttip0 + (n - j + 1) * ct * th for j in range(1, n + 1)])
        phi0 = np.zeros(n + 1)               # index 0 = node 0, index j = chain node j
        for j in range(n, 0, -1):
            phi0[j - 1] = phi0[j] + self.Tspring[j - 1] / self.kt[j - 1]
        self.phi0 = phi0
        self.phi_td0 = phi0[0] + self.Tspring[0] / p["drive.string_stiffness"]
        # lateral (docs/model.md 9.2, 9.4)
        if self.nl:
            self.Klat = clamped_free_klat(m.EI, self.latz)
            chi, kap = p["bit.side_share"], p["bit.radial_ratio"]
            et = np.zeros(self.nl)
            et[-1] = 1.0
            Fl = np.linalg.inv(self.Klat)
            self.x0 = Fl @ (et * (chi * self.Tb0 / r - self.Ff0))
            self.y0 = Fl @ (et * (self.N0 - kap * chi * abs(self.Tb0) / r))
            self.yf = self.y0[-1] + self.N0 / p["whipstock.face_stiffness"]
            self.latmass = np.array([self.mass[i] for i in self.free] + [self.mass[-1]])
        else:
            self.Klat = np.zeros((0, 0))
            self.x0 = self.y0 = np.zeros(0)
            self.yf = 0.0
            self.latmass = np.zeros(0)
        # state layout: positions [x(nl), y(nl), u(n), psi(n+1)], then velocities, then
        # 2 quadratures (int x_tip, int W_b)
        nl = self.nl
        self.ix, self.iy = 0, nl
        self.iu, self.ip = 2 * nl, 2 * nl + n
        self.npos = 2 * nl + n + n + 1
        self.nq = 2 * self.npos + 2

    def atol_vector(self, rtol):
        """atol_i = rtol * S_i: the deviations from the steady motion are small, so a pure
        relative tolerance would chase the nearly undamped ringing (zeta 0.0015, 3e4 rad/s,
        amplitude ~1e-10 m) of the stiff axial modes that each bit lift-off excites; S_i sets
        what each component must resolve (at rtol 1e-9: x, y 1e-10 m; u 1e-9 m; psi 1e-9 rad;
        x', y' 1e-6 m/s; u' 1e-5 m/s; psi' 1e-6 rad/s; int x dt 1e-12 m s; int W dt 1e-3 N s)."""
        nl, n = self.nl, self.n
        S = np.concatenate((np.full(2 * nl, 0.1), np.full(n, 1.0), np.full(n + 1, 1.0),
                            np.full(2 * nl, 1e3), np.full(n, 1e4), np.full(n + 1, 1e3),
                            [1e-3, 1e6]))
        return rtol * S * ATOL_SCALE

    def y_init(self):
        y = np.zeros(self.nq)
        nl = self.nl
        y[self.ix:self.ix + nl] = self.x0
        y[self.iy:self.iy + nl] = self.y0
        return y

    # ---- helpers on absolute quantities
    def contact(self, x, y, xd, yd, phid):  # docs/model.md 3
        p, m = self.p, self.m
        rh = math.hypot(x, y)
        dl = rh - m.beta
        if dl <= 0:
            return 0.0, 0.0, 0.0, 0.0
        nx, ny = x / rh, y / rh
        tx, ty = -ny, nx
        vn = xd * nx + yd * ny
        vr = xd * tx + yd * ty + m.r * phid
        Fn = max(0.0, p["contact.stiffness"] * dl + p["contact.damping"] * vn)
        Ft = p["contact.friction"] * (math.tanh(2 * vr) + 2 * vr / (1 + 4 * vr * vr)) * Fn
        return -Fn * nx - Ft * tx, -Fn * ny - Ft * ty, Fn, Ft * m.r

    def rhs(self, t, s):
        p, m = self.p, self.m
        n, nl, np_ = self.n, self.nl, self.npos
        th, v0, r = m.theta, m.v0, m.r
        q, v = s[:np_], s[np_:2 * np_]
        x, y = q[self.ix:self.ix + nl], q[self.iy:self.iy + nl]
        xd, yd = v[self.ix:self.ix + nl], v[self.iy:self.iy + nl]
        u, ud = q[self.iu:self.iu + n], v[self.iu:self.iu + n]
        psi, psid = q[self.ip:self.ip + n + 1], v[self.ip:self.ip + n + 1]
        phi = self.phi0 + th * t + psi          # absolute angles, node 0..n
        phid = th + psid
        zd = v0 + ud                           # absolute axial speeds
        acc = np.zeros(np_)
        # --- axial: springs on the deviations (the static offsets are balanced by z_s)
        Fz = self.mass * p["simulation.gravity"] - p["damping.axial"] * zd
        dz = np.empty(n)                        # z_j - z_{j-1}, z_{-1} = z_top = v0 t
        dz[0] = self.zs[0] + u[0]
        dz[1:] = (self.zs[1:] - self.zs[:-1]) + (u[1:] - u[:-1])
        fspr = self.ka * dz                      # tension-positive spring force (compression <0)
        Fz -= fspr
        Fz[:-1] += fspr[1:]
        # --- torsion, nodes 0..n
        kds, cds, cseg, ct = (p["drive.string_stiffness"], p["drive.string_damping"],
                              p["damping.torsional_segment"], p["damping.torsional"])
        Tq = np.zeros(n + 1)
        Tq[0] = (self.Tspring[0] - kds * psi[0]) + cds * (th - phid[0])
        # spring j between node j-1 and j: torque k_t,j (phi_{j-1} - phi_j) + c_seg(...)
        tw = self.Tspring + self.kt * (psi[:-1] - psi[1:]) + cseg * (psid[:-1] - psid[1:])
        Tq[:-1] -= tw
        Tq[1:] += tw
        Tq[1:] -= ct * phid[1:]
        # --- bit (docs/model.md 4)
        ztip_rel = (self.zs[-1] + u[-1]) - self.zr0     # z_tip - z_rock(t)
        pen = ztip_rel - p["bit.surface_amplitude"] * math.sin(p["bit.lobes"] * phi[-1])
        Wb = p["bit.stiffness"] * pen if pen > 0 else 0.0
        Tb = Wb * m.bit_torque_factor(phid[-1])
        Fz[-1] -= Wb + p["whipstock.support_force"] * math.sin(p["whipstock.angle"])
        Tq[-1] -= Tb
        # --- lateral
        if nl:
            cb, e = p["damping.lateral"], p["tool.eccentricity"]
            Fx = -cb * xd - self.Klat @ x
            Fy = -cb * yd - self.Klat @ y
            for li, ci in enumerate(self.free):     # free nodes: casing contact + unbalance
                cx, cy, Fn, Tc = self.contact(x[li], y[li], xd[li], yd[li], phid[ci + 1])
                if Fn > 0:
                    Fx[li] += cx
                    Fy[li] += cy
                    Fz[ci] -= math.tanh(zd[ci] / p["contact.axial_slip_velocity"]) * p["contact.friction"] * Fn
                    Tq[ci + 1] -= Tc
                fu = self.latmass[li] * e * phid[ci + 1] ** 2
                Fx[li] += fu * math.cos(phi[ci + 1])
                Fy[li] += fu * math.sin(phi[ci + 1])
            # tip (docs/model.md 9.3)
            pw = self.yf - y[-1]
            N = 0.0
            if pw > 0:
                N = max(0.0, p["whipstock.face_stiffness"] * pw - p["whipstock.face_damping"] * yd[-1])
            vf = xd[-1] + r * phid[-1]
            Ff = -p["whipstock.face_friction"] * N * math.tanh(vf / p["whipstock.slip_velocity"])
            chi, kap = p["bit.side_share"], p["bit.radial_ratio"]
            fu = self.latmass[-1] * e * phid[-1] ** 2
            Fx[-1] += Ff + chi * Tb / r + fu * math.cos(phi[-1])
            Fy[-1] += N - kap * chi * abs(Tb) / r + fu * math.sin(phi[-1])
            Tq[-1] += r * Ff
            acc[self.ix:self.ix + nl] = Fx / self.latmass
            acc[self.iy:self.iy + nl] = Fy / self.latmass
        acc[self.iu:self.iu + n] = Fz / self.mass
        Jall = np.concatenate(([p["drive.string_inertia"]], self.J))
        acc[self.ip:self.ip + n + 1] = Tq / Jall
        out = np.empty(self.nq)
        out[:np_] = v
        out[np_:2 * np_] = acc
        out[-2] = x[-1] if nl else 0.0
        out[-1] = Wb
        return out

    def prepare_fast(self):
        """Constants of rhs_fast, the same right-hand side as rhs in scalar Python (about
        3x faster for these small vectors; selfcheck.py checks the two agree)."""
        p, m = self.p, self.m
        self._c = dict(
            n=self.n, nl=self.nl, npos=self.npos, ix=self.ix, iy=self.iy, iu=self.iu, ip=self.ip,
            th=m.theta, v0=m.v0, r=m.r, g=p["simulation.gravity"], ca=p["damping.axial"],
            mass=[float(v) for v in self.mass], J=[p["drive.string_inertia"]] + [float(v) for v in self.J],
            zs=[float(v) for v in self.zs], ka=[float(v) for v in self.ka], kt=[float(v) for v in self.kt],
            Tsp=[float(v) for v in self.Tspring], phi0=[float(v) for v in self.phi0], zr0=self.zr0,
            kds=p["drive.string_stiffness"], cds=p["drive.string_damping"],
            cseg=p["damping.torsional_segment"], ct=p["damping.torsional"],
            s0=p["bit.surface_amplitude"], nb=p["bit.lobes"], kc=p["bit.stiffness"],
            Fobs=p["whipstock.support_force"] * math.sin(p["whipstock.angle"]),
            cb=p["damping.lateral"], e=p["tool.eccentricity"],
            K=[[float(v) for v in row] for row in self.Klat], latmass=[float(v) for v in self.latmass],
            free=list(self.free), yf=self.yf, kw=p["whipstock.face_stiffness"],
            cw=p["whipstock.face_damping"], muw=p["whipstock.face_friction"],
            vw=p["whipstock.slip_velocity"], chi=p["bit.side_share"], kap=p["bit.radial_ratio"],
            vs=p["contact.axial_slip_velocity"], mur=p["contact.friction"],
            eps=p["bit.steepness"], tau=p["bit.decay"], mue=p["bit.static_friction"],
            mud=p["bit.dynamic_friction"], cut=m.cut)

    def rhs_fast(self, t, s):
        c = self._c
        n, nl, np_ = c["n"], c["nl"], c["npos"]
        th, r = c["th"], c["r"]
        sl = s.tolist()
        iu, ip = c["iu"], c["ip"]
        u = sl[iu:iu + n]
        ud = sl[np_ + iu:np_ + iu + n]
        psi = sl[ip:ip + n + 1]
        psid = sl[np_ + ip:np_ + ip + n + 1]
        phi = [c["phi0"][j] + th * t + psi[j] for j in range(n + 1)]
        phid = [th + v for v in psid]
        zd = [c["v0"] + v for v in ud]
        mass, zs, ka = c["mass"], c["zs"], c["ka"]
        Fz = [mass[j] * c["g"] - c["ca"] * zd[j] for j in range(n)]
        prev_z = 0.0
        for j in range(n):
            zj = zs[j] + u[j]
            f = ka[j] * (zj - prev_z)
            Fz[j] -= f
            if j:
                Fz[j - 1] += f
            prev_z = zj
        kt, Tsp, cseg, ct = c["kt"], c["Tsp"], c["cseg"], c["ct"]
        Tq = [0.0] * (n + 1)
        Tq[0] = (Tsp[0] - c["kds"] * psi[0]) + c["cds"] * (th - phid[0])
        for j in range(n):
            tw = Tsp[j] + kt[j] * (psi[j] - psi[j + 1]) + cseg * (psid[j] - psid[j + 1])
            Tq[j] -= tw
            Tq[j + 1] += tw - ct * phid[j + 1]
        pen = (zs[-1] + u[-1]) - c["zr0"] - c["s0"] * math.sin(c["nb"] * phi[-1])
        Wb = c["kc"] * pen if pen > 0 else 0.0
        w = phid[-1]
        fw = (2 / math.pi) * math.atan(c["eps"] * w) * ((c["mue"] - c["mud"]) / (1 + c["tau"] * abs(w)) + c["mud"])
        Tb = Wb * ((2.0 / 3.0) * r * fw + c["cut"])
        Fz[-1] -= Wb + c["Fobs"]
        Tq[-1] -= Tb
        out = np.empty(self.nq)
        out[:np_] = s[np_:2 * np_]
        if nl:
            ix, iy = c["ix"], c["iy"]
            x = sl[ix:ix + nl]
            y = sl[iy:iy + nl]
            xd = sl[np_ + ix:np_ + ix + nl]
            yd = sl[np_ + iy:np_ + iy + nl]
            K, cb, e, lm = c["K"], c["cb"], c["e"], c["latmass"]
            Fx = [-cb * xd[i] - sum(K[i][j] * x[j] for j in range(nl)) for i in range(nl)]
            Fy = [-cb * yd[i] - sum(K[i][j] * y[j] for j in range(nl)) for i in range(nl)]
            for li, ci in enumerate(c["free"]):
                cx, cy, Fn, Tc = self.contact(x[li], y[li], xd[li], yd[li], phid[ci + 1])
                if Fn > 0:
                    Fx[li] += cx
                    Fy[li] += cy
                    Fz[ci] -= math.tanh(zd[ci] / c["vs"]) * c["mur"] * Fn
                    Tq[ci + 1] -= Tc
                fu = lm[li] * e * phid[ci + 1] ** 2
                Fx[li] += fu * math.cos(phi[ci + 1])
                Fy[li] += fu * math.sin(phi[ci + 1])
            pw = c["yf"] - y[-1]
            N = 0.0
            if pw > 0:
                N = max(0.0, c["kw"] * pw - c["cw"] * yd[-1])
            vf = xd[-1] + r * w
            Ff = -c["muw"] * N * math.tanh(vf / c["vw"])
            fu = lm[-1] * e * w * w
            Fx[-1] += Ff + c["chi"] * Tb / r + fu * math.cos(phi[-1])
            Fy[-1] += N - c["kap"] * c["chi"] * abs(Tb) / r + fu * math.sin(phi[-1])
            Tq[-1] += r * Ff
            for i in range(nl):
                out[np_ + ix + i] = Fx[i] / lm[i]
                out[np_ + iy + i] = Fy[i] / lm[i]
            out[-2] = x[-1]
        else:
            out[-2] = 0.0
        for j in range(n):
            out[np_ + iu + j] = Fz[j] / mass[j]
        J = c["J"]
        for j in range(n + 1):
            out[np_ + ip + j] = Tq[j] / J[j]
        out[-1] = Wb
        return out

    # ---- derived signals on arrays of dense-output states (columns = times)
    def sig(self, name, t, S):
        m, p = self.m, self.p
        np_, n, nl = self.npos, self.n, self.nl
        if name == "x_tip":
            return S[self.ix + nl - 1]
        if name.startswith("absx"):
            return np.abs(S[self.ix + int(name[4:])])
        if name.startswith("rho"):
            li = int(name[3:])
            return np.hypot(S[self.ix + li], S[self.iy + li])
        if name == "w_tip":
            return m.theta + S[np_ + self.ip + n]
        if name == "drive":
            psi0, psid0 = S[self.ip], S[np_ + self.ip]
            return (self.Tspring[0] - p["drive.string_stiffness"] * psi0
                    - p["drive.string_damping"] * psid0)
        if name in ("absTb", "Wb"):
            u = S[self.iu + n - 1]
            phi = self.phi0[-1] + m.theta * t + S[self.ip + n]
            pen = (self.zs[-1] + u) - self.zr0 - p["bit.surface_amplitude"] * np.sin(p["bit.lobes"] * phi)
            Wb = np.where(pen > 0, p["bit.stiffness"] * pen, 0.0)
            if name == "Wb":
                return Wb
            w = m.theta + S[np_ + self.ip + n]
            return np.abs(Wb * ((2.0 / 3.0) * m.r * m.f_vec(w) + m.cut))
        raise KeyError(name)


def extremum(stage, sol, name, tg, Sg, kind, ncand=8):
    """max (kind=+1) or min (kind=-1) of a signal over [tg[0], tg[-1]] of the dense output."""
    vals = kind * stage.sig(name, tg, Sg)
    best_t, best = tg[int(np.argmax(vals))], float(np.max(vals))
    # local maxima of the grid (interior), best few
    idx = np.where((vals[1:-1] >= vals[:-2]) & (vals[1:-1] >= vals[2:]))[0] + 1
    if idx.size:
        idx = idx[np.argsort(-vals[idx])][:ncand]
        for i in idx:
            fun = lambda tt: -kind * float(stage.sig(name, np.array([tt]), sol(tt).reshape(-1, 1))[0])
            res = minimize_scalar(fun, bounds=(tg[i - 1], tg[i + 1]), method="bounded",
                                  options={"xatol": 1e-13 + 1e-15 * tg[i]})
            if -res.fun > best:
                best, best_t = -res.fun, res.x
    return kind * best, best_t


def run_stage(model, k, T, ts, rtol, atol, method, grid, log, max_step=2e-4):
    st = Stage(model, k)
    t0 = time.time()
    st.prepare_fast()
    sol = solve_ivp(st.rhs_fast, (0.0, T), st.y_init(), method=method, rtol=rtol,
                    atol=st.atol_vector(rtol) if atol is None else atol,
                    dense_output=True, max_step=max_step if max_step > 0 else np.inf)
    if not sol.success:
        raise SystemExit("stage %d: solver failed: %s" % (k, sol.message))
    tint = time.time() - t0
    ng = max(3, int(round((T - ts) / grid)) + 1)
    tg = np.linspace(ts, T, ng)
    Sg = sol.sol(tg)
    S = sol.sol
    res = {"stage": k, "dof": st.npos}
    if st.nl:
        xmax, _ = extremum(st, S, "x_tip", tg, Sg, +1)
        xmin, _ = extremum(st, S, "x_tip", tg, Sg, -1)
        nodes = {}
        for li, ci in enumerate(st.free):
            name = "AB"[ci]
            ax, _ = extremum(st, S, "absx%d" % li, tg, Sg, +1)
            rh, _ = extremum(st, S, "rho%d" % li, tg, Sg, +1)
            nodes[name] = {"max_abs_x_mm": ax * 1e3, "max_radius_mm": rh * 1e3}
        res["nodes"] = nodes
    else:
        res["nodes"] = {}
    wmin, _ = extremum(st, S, "w_tip", tg, Sg, -1)
    wmax, _ = extremum(st, S, "w_tip", tg, Sg, +1)
    tbmax, _ = extremum(st, S, "absTb", tg, Sg, +1)
    drv, _ = extremum(st, S, "drive", tg, Sg, +1)
    qs, qT = S(ts), S(T)
    tip = {"min_speed_rad_s": wmin, "max_speed_rad_s": wmax,
           "mean_wob_N": (qT[-1] - qs[-1]) / (T - ts),
           "max_abs_bit_torque_Nm": tbmax, "max_drive_torque_Nm": drv}
    if st.nl:
        tip["x_range_mm"] = (xmax - xmin) * 1e3
        tip["mean_x_mm"] = (qT[-2] - qs[-2]) / (T - ts) * 1e3
        tip["min_x_mm"], tip["max_x_mm"] = xmin * 1e3, xmax * 1e3
    res["tip"] = tip
    res["solver"] = {"method": method, "rtol": rtol, "atol": atol, "max_step": max_step,
                     "steps": int(sol.t.size - 1),
                     "rhs_evals": int(sol.nfev), "jac_evals": int(sol.njev),
                     "wall_s": time.time() - t0, "integrate_s": tint}
    res["stick_slip"] = (wmax - wmin) / (2 * model.theta)
    if log:
        print("stage %d: %d steps, %d rhs, %.1f s" % (k, sol.t.size - 1, sol.nfev, time.time() - t0),
              file=sys.stderr)
    return res, st, sol


# ---------------------------------------------------------------- docs/model.md 6
def beam_column(EI, L, P, T, F, z, digits=40):
    """w = x + i y at z of EI w'' - i T w' + P w = P w(L) + i F (L - z), w(0) = w'(0) = 0
    (docs/model.md 6), closed form for P > 0.  x is ~1e-5 of y and of the terms that cancel
    (F L / P is about 1 m), so the closed form runs in mpmath at `digits` digits when
    python3-mpmath is installed (numpy complex128 otherwise: x to about 1e-6 relative)."""
    try:
        import mpmath as mp
    except ImportError:
        mp = None
    if P > 0 and mp is not None:
        with mp.workdps(digits):
            EI_, L_, P_, T_, F_, z_ = (mp.mpf(v) for v in (EI, L, P, T, F, z))
            I = mp.mpc(0, 1)
            disc = mp.sqrt(T_ * T_ + 4 * EI_ * P_)
            k1, k2 = (T_ + disc) / (2 * EI_), (T_ - disc) / (2 * EI_)
            b = -I * F_ / P_
            c = I * F_ * L_ / P_ + T_ * F_ / P_ ** 2
            A = mp.matrix([[1, 1, 1], [I * k1, I * k2, 0],
                           [mp.exp(I * k1 * L_), mp.exp(I * k2 * L_), 0]])
            C1, C2, wL = mp.lu_solve(A, mp.matrix([-c, -b, -c - b * L_]))
            w = C1 * mp.exp(I * k1 * z_) + C2 * mp.exp(I * k2 * z_) + wL + c + b * z_
            return complex(w)
    if P > 0:
        disc = np.sqrt(complex(T * T + 4 * EI * P))
        k1, k2 = (T + disc) / (2 * EI), (T - disc) / (2 * EI)
        b = -1j * F / P
        # w = C1 e^{i k1 z} + C2 e^{i k2 z} + a + b z, a = wL + i F L / P + T F / P^2
        # unknowns C1, C2, wL
        c = 1j * F * L / P + T * F / P ** 2
        A = np.array([[1, 1, 1],
                      [1j * k1, 1j * k2, 0],
                      [np.exp(1j * k1 * L), np.exp(1j * k2 * L), 0]], dtype=complex)
        rhs = np.array([-c, -b, -c - b * L], dtype=complex)
        C1, C2, wL = np.linalg.solve(A, rhs)
        a = wL + c
        return C1 * np.exp(1j * k1 * z) + C2 * np.exp(1j * k2 * z) + a + b * z
    return beam_column_ode(EI, L, P, T, F, z)


def beam_column_ode(EI, L, P, T, F, z):
    """The same boundary-value problem by shooting (linear in the unknown w(L)):
    w(L) = w0(L) + wL w1(L) with w0 the solution for the load with w(L) = 0 and w1 the
    response to P wL; valid for every P >= 0 (the P = 0 limit of docs/model.md 6)."""
    def solve(wL, load):
        f = lambda zz, Y: [Y[1], (1j * T * Y[1] - P * Y[0] + P * wL + load * 1j * F * (L - zz)) / EI]
        s = solve_ivp(f, (0, L), np.array([0j, 0j]), rtol=1e-13, atol=1e-22, method="DOP853",
                      dense_output=True)
        return s.sol
    s0, s1 = solve(0.0, 1.0), solve(1.0, 0.0)
    # w(L) = s0(L) + wL s1(L) = wL  ->  wL = s0(L) / (1 - s1(L))
    wL = s0(L)[0] / (1 - s1(L)[0]) if P > 0 else 0.0
    return s0(z)[0] + wL * s1(z)[0]


# ---------------------------------------------------------------- driver
def simulate(over, duration=None, settle=None, rtol=1e-9, atol=None, method="Radau",
             grid=2e-5, stages=(1, 2, 3), log=True, max_step=2e-4):
    p = make_params(over)
    if duration is not None:
        p["simulation.duration"] = duration
    if settle is not None:
        p["simulation.settle_time"] = settle
    T = p["simulation.duration"]
    ts = T / 2 if p["simulation.settle_time"] == "auto" else p["simulation.settle_time"]
    model = Model(p)
    out_st = []
    for k in stages:
        res, st, sol = run_stage(model, k, T, ts, rtol, atol, method, grid, log, max_step)
        out_st.append(res)
    ideal, wl, mt = model.window()
    by = {s["stage"]: s for s in out_st}
    met = {}
    if 1 in by:
        met["w1_mm"] = by[1]["tip"]["x_range_mm"]
    if 2 in by:
        met["w2_mm"] = by[2]["tip"]["x_range_mm"]
    b3 = None
    if 3 in by:
        P = model.W0 if p["stage3.wob"] == "auto" else p["stage3.wob"]
        Tq = by[3]["tip"]["max_abs_bit_torque_Nm"] if p["stage3.torque"] == "auto" else p["stage3.torque"]
        Fl = p["stage3.lateral_force"]
        wA = beam_column(model.EI, model.L, P, Tq, Fl, model.L1)
        wT = beam_column(model.EI, model.L, P, Tq, Fl, model.L)
        met["w3_mm"] = abs(wA.real) * 1e3
        b3 = {"P_N": P, "T_Nm": Tq, "F_lat_N": Fl, "x_at_A_mm": wA.real * 1e3,
              "y_at_A_mm": wA.imag * 1e3, "y_tip_mm": wT.imag * 1e3}
    if all(k in met for k in ("w1_mm", "w2_mm", "w3_mm")):
        met["overcut_mm"] = met["w1_mm"] + met["w2_mm"] + met["w3_mm"]
        met["final_width_mm"] = ideal * 1e3 + met["overcut_mm"]
    met["ideal_width_mm"] = ideal * 1e3
    radii = [nd["max_radius_mm"] for s in out_st if s["stage"] < 3 for nd in s["nodes"].values()]
    if radii:
        met["clearance_mm"] = model.beta * 1e3 - max(radii)
    met["rop_m_per_h"] = model.ROP * 3600
    met["window_length_m"] = wl
    met["milling_time_h"] = mt / 3600
    met["peak_bit_torque_Nm"] = max(s["tip"]["max_abs_bit_torque_Nm"] for s in out_st)
    met["stick_slip"] = max(s["stick_slip"] for s in out_st)
    met["peak_drive_torque_Nm"] = max(s["tip"]["max_drive_torque_Nm"] for s in out_st)
    doc = {"parameters": {k: v for k, v in p.items()}, "settle_time_s": ts,
           "metrics": met, "stages": out_st}
    if b3:
        doc["stage3_static"] = b3
    return doc


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="independent reference of the window-milling model (docs/model.md section 9); "
                    "the method is in the module docstring and README.md")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--settle", type=float)
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--atol", type=float, default=None,
                    help="scalar atol (default: the scaled vector rtol * S_i)")
    ap.add_argument("--method", default="Radau")
    ap.add_argument("--grid", type=float, default=2e-5, help="extremum search grid, s")
    ap.add_argument("--stages", default="1,2,3")
    ap.add_argument("--max-step", type=float, default=2e-4,
                    help="largest step, s (0: none); see the module doc: keeps Radau from "
                         "damping the tool's 600 Hz torsional mode numerically")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    over = {}
    for kv in a.set:
        k, _, v = kv.partition("=")
        over[k.strip()] = v.strip()
    if "simulation.settle_time" in over and a.settle is None and over["simulation.settle_time"] != "auto":
        a.settle = float(over.pop("simulation.settle_time"))
    if "simulation.duration" in over and a.duration is None:
        a.duration = float(over.pop("simulation.duration"))
    t0 = time.time()
    doc = simulate(over, a.duration, a.settle, a.rtol, a.atol, a.method, a.grid,
                   tuple(int(s) for s in a.stages.split(",")), max_step=a.max_step)
    doc["wall_s"] = time.time() - t0
    txt = json.dumps(doc, indent=2)
    if a.json and a.json != "-":
        with open(a.json, "w") as fh:
            fh.write(txt + "\n")
    else:
        print(txt)
    for k, v in doc["metrics"].items():
        print("%-24s %.10g" % (k, v), file=sys.stderr)


if __name__ == "__main__":
    main()
