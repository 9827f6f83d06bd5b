"""One peer propagating the benchmark leg (a 700 km circular-ish orbit over T/16) in a Python loop.

    python bench/peers.py scipy|pykep|heyoka|scipy-j2|heyoka-j2|heyoka-j2-batch [--tol 1e-8] [--procs N]

Prints one JSON line: legs per second on one core, and the final position (to check that every peer
computes the same leg as rpod). The state matches rpod::bench::peer_leg_state. The -j2 peers propagate
the same leg in the same J2 field (one body, at a relative tolerance of 1e-8; rpod integrates target
and chaser together at 1e-7, which gives every Δv to 1e-4 of the same world at 1e-12).
heyoka-j2-batch flies the leg in hy.recommended_simd_size() lanes at once (taylor_adaptive_batch), one
T/16 leg a call like heyoka-j2, and counts a call as that many legs; --tol sets both heyoka-j2 modes'
tolerance. --procs N times the loop in N processes at once (one a core) and prints their summed legs/s.
"""
import argparse
import json
import math
import time

MU = 398600.4418
R = 6378.137 + 700.0
V = math.sqrt(MU / R)
R0 = [R, 0.0, 0.0]
V0 = [0.0, V * 1.001, 0.01]
DT = 2.0 * math.pi / math.sqrt(MU / R**3) / 16.0
J2 = 1.08262668e-3
RE = 6378.137


BARRIER = None  # set in each of --procs N processes: they start timing together


def timed(leg, n):
    leg()  # warm up
    if BARRIER is not None:
        BARRIER.wait()
    t = time.perf_counter()
    for _ in range(n):
        out = leg()
    dt = time.perf_counter() - t
    return n / dt, out


def measure(peer, tol):
    if peer == "scipy":
        import numpy as np
        from scipy.integrate import solve_ivp

        def f(_t, y):
            r3 = (y[0] ** 2 + y[1] ** 2 + y[2] ** 2) ** 1.5
            return [y[3], y[4], y[5], -MU * y[0] / r3, -MU * y[1] / r3, -MU * y[2] / r3]

        y0 = np.array(R0 + V0)

        def leg():
            s = solve_ivp(f, (0.0, DT), y0, method="DOP853", rtol=1e-12, atol=1e-12)
            return list(s.y[:3, -1])

        rate, out = timed(leg, 100)
        what = "scipy solve_ivp DOP853, rtol 1e-12"
    elif peer == "pykep":
        import pykep as pk

        def leg():
            r, _v = pk.propagate_lagrangian(rv=[R0, V0], tof=DT, mu=MU)
            return list(r)

        rate, out = timed(leg, 200000)
        what = "pykep propagate_lagrangian (C++)"
    elif peer == "heyoka":
        import heyoka as hy

        x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
        r3 = (x**2 + y**2 + z**2) ** 1.5
        sys_ = [(x, vx), (y, vy), (z, vz), (vx, -MU * x / r3), (vy, -MU * y / r3), (vz, -MU * z / r3)]
        state = [float(v) for v in R0 + V0]
        ta = hy.taylor_adaptive(sys_, state, tol=1e-16)

        def leg():
            ta.state[:] = state
            ta.time = 0.0
            ta.propagate_until(DT)
            return [float(ta.state[0]), float(ta.state[1]), float(ta.state[2])]

        rate, out = timed(leg, 50000)
        what = "heyoka taylor_adaptive, tol 1e-16"
    elif peer == "scipy-j2":
        import numpy as np
        from scipy.integrate import solve_ivp

        def f(_t, y):
            r2 = y[0] ** 2 + y[1] ** 2 + y[2] ** 2
            r = math.sqrt(r2)
            k = -MU / (r2 * r)
            q = -1.5 * J2 * MU * RE * RE / (r2 * r2 * r)
            w = 5.0 * y[2] ** 2 / r2
            return [y[3], y[4], y[5], k * y[0] + q * y[0] * (1 - w), k * y[1] + q * y[1] * (1 - w),
                    k * y[2] + q * y[2] * (3 - w)]

        y0 = np.array(R0 + V0)

        def leg():
            s = solve_ivp(f, (0.0, DT), y0, method="DOP853", rtol=1e-8, atol=1e-12)
            return list(s.y[:3, -1])

        rate, out = timed(leg, 300)
        what = "scipy solve_ivp DOP853, J2, rtol 1e-8 (one body)"
    elif peer in ("heyoka-j2", "heyoka-j2-batch"):
        import heyoka as hy

        x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
        r2 = x**2 + y**2 + z**2
        r3 = r2**1.5
        q = -1.5 * J2 * MU * RE * RE / (r2 * r2 * r2**0.5)
        w = 5.0 * z**2 / r2
        sys_ = [(x, vx), (y, vy), (z, vz), (vx, -MU * x / r3 + q * x * (1 - w)),
                (vy, -MU * y / r3 + q * y * (1 - w)), (vz, -MU * z / r3 + q * z * (3 - w))]
        state = [float(v) for v in R0 + V0]
        if peer == "heyoka-j2":
            ta = hy.taylor_adaptive(sys_, state, tol=tol)

            def leg():
                ta.state[:] = state
                ta.time = 0.0
                ta.propagate_until(DT)
                return [float(ta.state[0]), float(ta.state[1]), float(ta.state[2])]

            rate, out = timed(leg, 50000)
            what = f"heyoka taylor_adaptive, J2, tol {tol:g} (one body)"
        else:
            import numpy as np

            lanes = hy.recommended_simd_size()
            s0 = np.repeat(np.array(state).reshape(6, 1), lanes, axis=1)
            ta = hy.taylor_adaptive_batch(sys_, s0, tol=tol)

            def leg():
                ta.set_time(0.0)
                ta.state[:] = s0
                ta.propagate_until(DT)
                return [float(v) for v in ta.state[:3, 0]]

            rate, out = timed(leg, 50000)
            rate *= lanes  # a call flies one leg in each lane
            what = f"heyoka taylor_adaptive_batch ({lanes} lanes), J2, tol {tol:g} (one body a lane)"
    else:
        raise SystemExit(f"unknown peer {peer}")
    return {"peer": peer, "what": what, "legs_per_s": rate, "r_km": out}


def worker(peer, tol, barrier, results):
    global BARRIER
    BARRIER = barrier
    results.put(measure(peer, tol))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("peer")
    ap.add_argument("--tol", type=float, default=1e-8, help="heyoka-j2 and heyoka-j2-batch's tolerance")
    ap.add_argument("--procs", type=int, default=1, help="time the loop in this many processes at once")
    a = ap.parse_args()
    if a.procs == 1:
        print(json.dumps(measure(a.peer, a.tol)))
        return
    import multiprocessing as mp

    barrier, results = mp.Barrier(a.procs, timeout=300), mp.Queue()
    ps = [mp.Process(target=worker, args=(a.peer, a.tol, barrier, results)) for _ in range(a.procs)]
    for p in ps:
        p.start()
    for p in ps:
        p.join()
    if any(p.exitcode != 0 for p in ps):
        raise SystemExit(f"a process failed: exit codes {[p.exitcode for p in ps]}")
    each = [results.get() for _ in ps]
    print(json.dumps({"peer": a.peer, "what": f"{each[0]['what']}, {a.procs} processes, summed",
                      "legs_per_s": sum(r["legs_per_s"] for r in each), "r_km": each[0]["r_km"],
                      "procs": a.procs, "legs_per_s_each": [r["legs_per_s"] for r in each]}))


if __name__ == "__main__":
    main()
