"""Flexible pendulum in Exudyn (ObjectBeamGeometricallyExact2D), fixture for flexbody.

A straight beam of length 1 m, 10 elements, pinned (x, y) at node 0, released horizontally
under gravity; implicit generalized-alpha (rho_inf = 0.9), h = 5e-4 s, t = 0..1 s.
Section: rhoA = 1 kg/m, rhoI = 5e-5 kg m, EI = 50 N m^2, EA = 1e6 N, kappa*GA = 3.3333e5 N.
Writes assets/reference/flexbody/exudyn_flexible_pendulum.csv: t, tip x, tip y (every 10 steps).

Run: /work/venvs/flexbody/bin/python scripts/reference/flexbody_exudyn_pendulum.py [elements step]
(with arguments the output is exudyn_flexible_pendulum_<elements>el.csv, a convergence study).
"""
import os
import sys
import time

import exudyn as exu
from exudyn.itemInterface import ObjectBeamGeometricallyExact2D, SensorNode
from exudyn.beams import GenerateStraightBeam

L = 1.0
NE = int(sys.argv[1]) if len(sys.argv) > 1 else 10
RHO_A, RHO_I, EI, EA, KGA = 1.0, 5e-5, 50.0, 1e6, 1e6 / 3.0
H = float(sys.argv[2]) if len(sys.argv) > 2 else 5e-4
T_END = 1.0


def build():
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    template = ObjectBeamGeometricallyExact2D(
        massPerLength=RHO_A, crossSectionInertia=RHO_I, bendingStiffness=EI,
        axialStiffness=EA, shearStiffness=KGA)
    info = GenerateStraightBeam(mbs, positionOfNode0=[0, 0, 0], positionOfNode1=[L, 0, 0],
                                numberOfElements=NE, beamTemplate=template,
                                gravity=[0, -9.81, 0], fixedConstraintsNode0=[1, 1, 0])
    tip = info[0][-1]
    sensor = mbs.AddSensor(SensorNode(nodeNumber=tip, storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    return sc, mbs, sensor


def settings():
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = int(round(T_END / H))
    s.timeIntegration.endTime = T_END
    s.timeIntegration.generalizedAlpha.spectralRadius = 0.9
    s.timeIntegration.newton.relativeTolerance = 1e-10
    s.timeIntegration.newton.absoluteTolerance = 1e-12
    s.timeIntegration.verboseMode = 0
    s.solutionSettings.writeSolutionToFile = False
    s.solutionSettings.sensorsWritePeriod = 10 * H
    return s


def main():
    sc, mbs, sensor = build()
    t0 = time.perf_counter()
    mbs.SolveDynamic(settings())
    wall = time.perf_counter() - t0
    data = mbs.GetSensorStoredData(sensor)
    out = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "reference", "flexbody",
                       "exudyn_flexible_pendulum.csv" if len(sys.argv) == 1
                       else f"exudyn_flexible_pendulum_{NE}el.csv")
    with open(out, "w") as f:
        f.write(f"# exudyn {exu.config.Version()}; {__doc__.splitlines()[0]}\n")
        f.write("t,tip_x,tip_y\n")
        for row in data:
            f.write(f"{row[0]:.6f},{row[1]:.12e},{row[2]:.12e}\n")
    print(f"wrote {len(data)} rows to {out}; solve wall time {wall:.3f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
