#!/usr/bin/python3
"""Independent peer computation of scalar relay (sign-law) systems with Siconos.

    s' = 30*lambda + Delta(t),  lambda in -sign(s) (bounds [-1, 1]),  s(0) = 2,  t in [0, 3]

relay_sat:    Delta(t) = 5 sin t + 0.5 sin(200 pi t)
relay_nodist: Delta(t) = 0

Siconos' event-capturing time stepping (EulerMoreauOSI + TimeStepping) solves the
relay law as a complementarity problem (Relay OSNS, RelayNSL) at every step, so the
sliding phase s = 0 is held exactly rather than chattering. This deliberately shares
nothing with settle's own integrator; it is a reference to compare against.

Usage: siconos_peer.py [--case relay_sat|relay_nodist] [--h STEP]
Prints one JSON line; on failure prints "siconos_peer: <reason>" to stderr, exits 1.
"""
import argparse
import json
import math
import sys

T_END = 3.0
S0 = 2.0
U_MAX = 30.0


def delta_sat(t):
    return 5.0 * math.sin(t) + 0.5 * math.sin(200.0 * math.pi * t)


def delta_none(t):
    return 0.0


CASES = {"relay_sat": delta_sat, "relay_nodist": delta_none}


def simulate(delta, h):
    import numpy as np
    import siconos.kernel as sk
    import siconos.numerics as sn

    # Siconos' Python bindings only accept compiled C plugins (a .so name) for
    # setComputebFunction, not Python callables. FirstOrderLinearDS is a SWIG
    # director class, though, so overriding computeb in Python works: Siconos
    # itself calls computeb(t_k) and computeb(t_k+1) each step and weights them with
    # theta. With theta = 0.5 the disturbance is integrated by the trapezoid rule.
    class DisturbedDS(sk.FirstOrderLinearDS):
        def computeb(self, t):
            self.setb(np.array([delta(t)]))

    # A = 0 still has to be given as a matrix; b must exist before the first step
    # (otherwise the integrator decides there is no b term at all).
    ds = DisturbedDS(np.array([S0]), np.zeros((1, 1)))
    ds.setb(np.array([delta(0.0)]))

    # y = C x = s, input r = B lambda = 30 lambda; RelayNSL(1) means
    # -y in N_[-1,1](lambda), i.e. lambda in -sign(s).
    relation = sk.FirstOrderLinearTIR(np.eye(1), U_MAX * np.eye(1))
    inter = sk.Interaction(sk.RelayNSL(1, -1.0, 1.0), relation)

    nsds = sk.NonSmoothDynamicalSystem(0.0, T_END)
    nsds.insertDynamicalSystem(ds)
    nsds.link(inter, ds)

    sim = sk.TimeStepping(nsds, sk.TimeDiscretisation(0.0, h))
    # theta only affects b here (A = 0); lambda is always taken fully implicit
    # (at t_k+1), which is what makes the scheme hold s = 0 exactly when sliding.
    sim.insertIntegrator(sk.EulerMoreauOSI(0.5))
    # Lemke pivoting is a direct, finite method: for a 1x1 problem it gives the exact
    # complementarity solution with no iteration tolerance to tune (the default,
    # AVI_CAOFERRIS, would also work; PGS is iterative and needs a tolerance).
    sim.insertNonSmoothProblem(sk.Relay(sn.SICONOS_RELAY_LEMKE))

    ts, ss = [0.0], [S0]
    while sim.hasNextEvent():
        sim.computeOneStep()
        t = sim.nextTime()
        s = float(ds.x()[0])
        lam = float(inter.lambda_(0)[0])
        # The relay multiplier must stay inside its bounds; outside means the
        # solver failed silently.
        if not (math.isfinite(s) and abs(lam) <= 1.0 + 1e-9):
            raise RuntimeError("bad step at t=%g: s=%r lambda=%r" % (t, s, lam))
        ts.append(t)
        ss.append(s)
        sim.nextStep()
    return ts, ss


class _Parser(argparse.ArgumentParser):
    # Bad arguments are a failure like any other: one stderr line, exit code 1.
    def error(self, message):
        print("siconos_peer: %s" % message, file=sys.stderr)
        sys.exit(1)


def main():
    ap = _Parser()
    ap.add_argument("--case", default="relay_sat", choices=sorted(CASES))
    ap.add_argument("--h", type=float, default=1e-4)
    args = ap.parse_args()
    try:
        if not (args.h > 0.0 and args.h < T_END):
            raise ValueError("step must be in (0, %g)" % T_END)
        # Siconos never shortens the last step: if h does not divide the horizon it
        # silently stops short of T_END, so refuse such steps up front.
        if abs(round(T_END / args.h) * args.h - T_END) > 1e-9 * T_END:
            raise ValueError("step %g does not divide the horizon %g" % (args.h, T_END))
        ts, ss = simulate(CASES[args.case], args.h)
        if abs(ts[-1] - T_END) > 1e-6 * args.h + 1e-12:
            raise RuntimeError("simulation stopped at t=%r, not %g" % (ts[-1], T_END))
        # Trapezoid rule on the step values themselves (no interpolation between them).
        integral = sum(0.5 * (ts[i + 1] - ts[i]) * (abs(ss[i]) + abs(ss[i + 1]))
                       for i in range(len(ts) - 1))
        late = [abs(s) for t, s in zip(ts, ss) if t >= 1.0]
        out = {"case": args.case, "h": args.h, "integral_abs_s": integral,
               "s_end": ss[-1], "max_abs_s_after_1s": max(late),
               "steps": len(ts) - 1}
    except Exception as e:  # noqa: BLE001 - any failure must become a clean exit 1
        print("siconos_peer: %s" % (str(e).strip().splitlines() or [type(e).__name__])[0],
              file=sys.stderr)
        return 1
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
