#!/usr/bin/env python3
"""Exudyn's side of the peer comparison (benches/peer.sh, benches/peer-alpha.sh).

The model is the one `cargo bench --bench step -- --peer` and
`cargo bench --bench implicit -- --peer` run (benches/common.rs): Example 1's
cantilever without rigid zones. L = 0.8 m, EI = 13.5 N m^2, 0.72 kg/m,
EA = 1.8e7 N (RK4) or 1.8e9 N (generalized-alpha, Table I as printed),
Rayleigh damping alpha*M + beta*K with alpha = 0.1 1/s and beta = 1.6e-4 s,
clamped at x = 0, a unit force in global +y at the tip from t = 0, no gravity.

Exudyn builds it from 4 ObjectANCFCable2D elements (cubic Hermite positions,
nodal coordinates x, y, x', y'): 20 coordinates, of which the root's x, y
and y' are clamped, 17 free. Damping:
  beta*K  as the elements' strain-rate damping (axialDamping = beta*EA,
          bendingDamping = beta*EI), which linearised about the straight
          beam is beta times the element stiffness;
  alpha*M as the damping matrix of one ObjectGenericODE2 on all nodes; M is
          the elements' consistent mass, built here in closed form and
          checked against the mass matrix Exudyn assembles.

Clamping for the explicit solver. Exudyn's explicit integrators remove the
clamped coordinates ("eliminateConstraints") after solving with the whole
mass matrix, so with a consistent mass, which couples the root's
coordinates to its neighbour's, the free accelerations come out wrong. For
RK4 the same ObjectGenericODE2 therefore also carries a mass matrix that is
zero except on the clamped coordinates' diagonal, a mass 1e10 times the
largest entry of M: the free block of the inverse is then M_ff^-1 to about
1e-10, and the clamped accelerations are about 1e-10 of the free ones
before they are zeroed (factors 1e10 and 1e12 give the same tip to 12
digits). `rk4 --no-mass-fix` runs without it: the tip at 0.05 s is then
8.42e-3 m instead of 7.95e-3 m (flexlink: 7.95e-3 m). The implicit solver
keeps the constraints as Lagrange multipliers and gets no extra mass.

Usage (times are the in-process SolveDynamic call only, its set-up included,
the model built before; median of --reps, each from the reference state):
  exudyn_cantilever.py rk4   [--dt 2.5e-7] [--steps 200000] [--reps 3]
  exudyn_cantilever.py alpha [--dt 1e-4] [--end 0.5] [--tol 1e-5] [--reps 3]
  exudyn_cantilever.py static [--ea 1.8e7] [--elements 4]    # and the first frequency
  exudyn_cantilever.py history --solver alpha|rk4 [...]   # "t tip_y" every --every s
The last line of rk4 and alpha is the one the shell scripts parse.
"""
import argparse
import statistics
import sys
import time

import numpy as np
import exudyn as exu
from exudyn.itemInterface import (
    LoadForceVector, MarkerNodeCoordinate, MarkerNodePosition, NodePoint2DSlope1,
    NodePointGround, ObjectANCFCable2D, ObjectConnectorCoordinate, ObjectGenericODE2,
    VObjectANCFCable2D, VObjectConnectorCoordinate, VObjectGenericODE2,
)

LENGTH = 0.8        # m
EI = 13.5           # N m^2
RHO_A = 0.72        # kg/m
ALPHA = 0.1         # 1/s
BETA = 1.6e-4       # s
TIP_FORCE = 1.0     # N, global +y
ELEMENTS = 4
CLAMPED = (0, 1, 3)  # root node's x, y, y' (x' stays free: the slope may stretch)
EXPLICIT_MASS_FACTOR = 1e10


def hermite_mass(rho_a, le):
    """Consistent mass of one ANCF cable element, coordinates (x0, y0, x0', y0', x1, y1, x1', y1')."""
    m = rho_a * le / 420.0 * np.array([
        [156.0, 22.0 * le, 54.0, -13.0 * le],
        [22.0 * le, 4.0 * le**2, 13.0 * le, -3.0 * le**2],
        [54.0, 13.0 * le, 156.0, -22.0 * le],
        [-13.0 * le, -3.0 * le**2, -22.0 * le, 4.0 * le**2]])
    return np.kron(m, np.eye(2))  # same shape function for x and y


def system_mass(n, rho_a, length):
    le = length / n
    me = hermite_mass(rho_a, le)
    m = np.zeros((4 * (n + 1), 4 * (n + 1)))
    for e in range(n):
        m[4 * e:4 * e + 8, 4 * e:4 * e + 8] += me
    return m


def build(ea, explicit, n=ELEMENTS):
    """The cantilever; returns (mbs, tip node, free DOF count)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    le = LENGTH / n
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * le, 0.0, 1.0, 0.0]))
             for i in range(n + 1)]
    for e in range(n):
        mbs.AddObject(ObjectANCFCable2D(
            nodeNumbers=[nodes[e], nodes[e + 1]], length=le, massPerLength=RHO_A,
            bendingStiffness=EI, axialStiffness=ea,
            bendingDamping=BETA * EI, axialDamping=BETA * ea,
            visualization=VObjectANCFCable2D(show=False)))
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for c in CLAMPED:
        m_c = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
        mbs.AddObject(ObjectConnectorCoordinate(
            markerNumbers=[m_ground, m_c], visualization=VObjectConnectorCoordinate(show=False)))
    mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1])),
                                loadVector=[0.0, TIP_FORCE, 0.0]))

    mass = system_mass(n, RHO_A, LENGTH)
    mbs.Assemble()
    m_exudyn = mbs.ComputeLinearizedSystem()[0]
    assert np.allclose(m_exudyn, mass, rtol=1e-12, atol=1e-14 * np.abs(mass).max()), \
        "closed-form mass differs from Exudyn's"
    extra = np.zeros_like(mass)
    if explicit:
        for c in CLAMPED:
            extra[c, c] = EXPLICIT_MASS_FACTOR * np.abs(mass).max()
    mbs.AddObject(ObjectGenericODE2(
        nodeNumbers=nodes, massMatrix=extra, stiffnessMatrix=np.zeros_like(mass),
        dampingMatrix=ALPHA * mass, visualization=VObjectGenericODE2(show=False)))
    mbs.Assemble()
    return mbs, nodes[-1], 4 * (n + 1) - len(CLAMPED)


def settings(end, steps):
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = end
    ti.numberOfSteps = steps
    ti.verboseMode = 0
    ti.verboseModeFile = 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = end  # no sensors are defined
    s.show.computationTime = False
    s.show.statistics = False
    s.show.globalTimers = False
    return s


def rk4_settings(dt, steps):
    s = settings(dt * steps, steps)
    s.timeIntegration.explicit.eliminateConstraints = True
    s.timeIntegration.explicit.computeEndOfStepAccelerations = False
    return s, exu.DynamicSolverType.RK44


def alpha_settings(dt, end, tol):
    s = settings(end, int(round(end / dt)))
    ti = s.timeIntegration
    ti.generalizedAlpha.spectralRadius = 0.9
    ti.newton.useModifiedNewton = True
    ti.newton.absoluteTolerance = tol
    ti.adaptiveStep = False  # a fixed step, as flexlink's: fail rather than shrink it
    return s, exu.DynamicSolverType.GeneralizedAlpha


def tip(mbs, node):
    return mbs.GetNodeOutput(node, exu.OutputVariableType.Position)


def solve(ea, explicit, s, solver):
    """One solve from the reference state: (wall s, tip position at the end,
    free DOF, Newton iterations, Jacobians)."""
    mbs, node, dof = build(ea, explicit)
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(s, solverType=solver)
    wall = time.perf_counter() - t0
    if not ok:
        sys.exit(f"Exudyn's {solver} failed")
    it = mbs.sys["dynamicSolver"].it
    return wall, tip(mbs, node), dof, it.newtonStepsCount, it.newtonJacobiCount


def main():
    global TIP_FORCE
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=["rk4", "alpha", "static", "history"])
    ap.add_argument("--solver", choices=["rk4", "alpha"], default="alpha", help="for history")
    ap.add_argument("--ea", type=float, help="N; default 1.8e7 for rk4, 1.8e9 for alpha")
    ap.add_argument("--dt", type=float, help="s; default 2.5e-7 for rk4, 1e-4 for alpha")
    ap.add_argument("--steps", type=int, default=200_000, help="rk4 steps")
    ap.add_argument("--end", type=float, default=0.5, help="alpha end time (s)")
    ap.add_argument("--tol", type=float, default=1e-5, help="alpha Newton absoluteTolerance (N)")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--elements", type=int, default=ELEMENTS, help="for static and history")
    ap.add_argument("--force", type=float, default=TIP_FORCE, help="tip force (N), for history")
    ap.add_argument("--every", type=float, default=0.05, help="history sample interval (s)")
    ap.add_argument("--no-mass-fix", action="store_true", help="rk4 without the clamped-mass fix")
    a = ap.parse_args()
    solver = a.mode if a.mode in ("rk4", "alpha") else a.solver
    ea = a.ea if a.ea is not None else (1.8e7 if solver == "rk4" else 1.8e9)
    dt = a.dt if a.dt is not None else (2.5e-7 if solver == "rk4" else 1e-4)
    explicit = solver == "rk4" and not a.no_mass_fix
    TIP_FORCE = a.force

    if a.mode == "static":
        mbs, node, dof = build(ea, False, a.elements)
        m, k, _ = mbs.ComputeLinearizedSystem()  # about the straight beam
        free = [i for i in range(m.shape[0]) if i not in CLAMPED]
        w2 = np.linalg.eigvals(np.linalg.solve(m[np.ix_(free, free)], k[np.ix_(free, free)])).real
        omega1 = np.sqrt(w2.min())
        s = settings(1.0, 1)
        s.staticSolver.verboseMode = 0
        s.staticSolver.newton.absoluteTolerance = 1e-9 * TIP_FORCE
        assert mbs.SolveStatic(s)
        y = tip(mbs, node)[1]
        lin = TIP_FORCE * LENGTH**3 / (3 * EI)
        print(f"exudyn {exu.__version__} static ea={ea:g} elements={a.elements}: tip y {y:.9e} m, "
              f"F L^3/(3 EI) {lin:.9e} m, ratio {y / lin:.7f}; linearized omega1 {omega1:.9f} rad/s")
        return

    if a.mode == "history":
        mbs, node, dof = build(ea, explicit, a.elements)
        from exudyn.itemInterface import SensorNode
        sensor = mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True, writeToFile=False,
                                          outputVariableType=exu.OutputVariableType.Position))
        mbs.Assemble()
        if solver == "rk4":
            s, st = rk4_settings(dt, a.steps)
        else:
            s, st = alpha_settings(dt, a.end, a.tol)
        s.solution.sensors.writePeriod = a.every
        assert mbs.SolveDynamic(s, solverType=st)
        for t, x, y, _ in mbs.GetSensorStoredData(sensor):
            print(f"{t:.6f} {y:.12e}")
        return

    walls = []
    for _ in range(a.reps):
        if solver == "rk4":
            w, p, dof, _, _ = solve(ea, explicit, *rk4_settings(dt, a.steps))
            steps = a.steps
        else:
            w, p, dof, newton, jac = solve(ea, False, *alpha_settings(dt, a.end, a.tol))
            steps = int(round(a.end / dt))
        walls.append(w)
    med = statistics.median(walls)
    t_end = dt * steps
    if solver == "rk4":
        print(f"exudyn {exu.__version__} RK44 ancf elements={ELEMENTS} dof={dof} dt={dt:g} "
              f"steps={steps} damped: median {med / steps * 1e6:.3f} us/step, "
              f"{med / steps / dof * 1e9:.1f} ns/(step*dof), tip y at t={t_end:.4g} s: {p[1]:.6e} m")
    else:
        print(f"exudyn {exu.__version__} GeneralizedAlpha ancf elements={ELEMENTS} dof={dof} "
              f"dt={dt:g} steps={steps} tol={a.tol:g}: median {med * 1e3:.3f} ms, "
              f"{newton / steps:.2f} Newton iterations/step, {jac} Jacobians, tip y at t={t_end:.4g} s: {p[1]:.6e} m")


if __name__ == "__main__":
    main()
