#!/usr/bin/env python3
"""Generate the OpenSim reference fixtures of the `muscle` crate.

Writes small CSV files into assets/reference/muscle/ (see the README there):

* degroote_curves.csv   DeGrooteFregly2016Muscle calc* curve methods on dense grids
* millard_curves.csv    ActiveForceLengthCurve, FiberForceLengthCurve, ForceVelocityCurve,
                        TendonForceLengthCurve (OpenSim defaults): value, 1st and 2nd derivative
* first_order_activation.csv  MuscleFirstOrderActivationDynamicModel.calcDerivative(a, u)
* gait2392_muscles.csv  the 92 Thelen2003Muscle parameter sets of gait2392 subject01_simbody.osim
* gait2392_thelen_equilibrium.csv    Model.equilibrateMuscles() on those 92 Thelen muscles
* gait2392_thelen_force_velocity.csv Thelen's f_V and normalised fibre velocity as OpenSim
                                     computes them at set (non-equilibrium) fibre lengths
* gait2392_degroote_equilibrium.csv  the same muscles replaced by DeGrooteFregly2016Muscle
                                     (core parameters and path copied, De Groote curve defaults),
                                     including non-zero musculotendon lengthening speeds
* gait2392_millard_equilibrium.csv   the same muscles replaced by Millard2012EquilibriumMuscle
                                     (fiber_damping 0, OpenSim curve defaults), zero speeds

Usage (from the repository root, OpenSim 4.6 from PyPI):

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install -r scripts/reference/requirements-muscle.txt
    /tmp/venv/bin/python scripts/reference/muscle_opensim.py [path/to/subject01_simbody.osim]

The model path defaults to ../shared/data/opensim/gait2392/subject01_simbody.osim; it is only read
here, never by the Rust build or tests.
"""

import math
import os
import sys

import opensim as osim

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "assets", "reference", "muscle")
MODEL = os.path.join(ROOT, "..", "shared", "data", "opensim", "gait2392", "subject01_simbody.osim")


def fmt(x):
    return repr(float(x))


def linspace(a, b, n):
    return [a + (b - a) * i / (n - 1) for i in range(n)]


def write(name, header, rows):
    path = os.path.join(OUT, name)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(c if isinstance(c, str) else fmt(c) for c in r) + "\n")
    print(f"wrote {path} ({len(rows)} rows)")


def degroote_curves():
    m = osim.DeGrooteFregly2016Muscle()
    m.finalizeFromProperties()
    rows = []
    for x in linspace(0.2, 1.8, 161):
        rows.append(["active_fl", fmt(x), fmt(m.calcActiveForceLengthMultiplier(x)),
                     fmt(m.calcActiveForceLengthMultiplierDerivative(x))])
    for x in linspace(0.2, 1.8, 161):
        rows.append(["passive_fl", fmt(x), fmt(m.calcPassiveForceMultiplier(x)),
                     fmt(m.calcPassiveForceMultiplierDerivative(x))])
    for v in linspace(-1.0, 1.0, 101):
        rows.append(["force_velocity", fmt(v),
                     fmt(osim.DeGrooteFregly2016Muscle.calcForceVelocityMultiplier(v)), "nan"])
    for fv in linspace(0.0, 1.79, 101):
        rows.append(["force_velocity_inverse", fmt(fv),
                     fmt(osim.DeGrooteFregly2016Muscle.calcForceVelocityInverseCurve(fv)), "nan"])
    for lt in linspace(0.98, 1.06, 81):
        rows.append(["tendon_fl", fmt(lt), fmt(m.calcTendonForceMultiplier(lt)),
                     fmt(m.calcTendonForceMultiplierDerivative(lt))])
    for ft in linspace(0.0, 1.5, 61):
        rows.append(["tendon_fl_inverse", fmt(ft), fmt(m.calcTendonForceLengthInverseCurve(ft)),
                     "nan"])
    write("degroote_curves.csv", ["curve", "x", "value", "derivative"], rows)


def millard_curves():
    curves = {
        "active_fl": (osim.ActiveForceLengthCurve(), linspace(0.3, 2.0, 171)),
        "passive_fl": (osim.FiberForceLengthCurve(), linspace(0.9, 1.9, 101)),
        "force_velocity": (osim.ForceVelocityCurve(), linspace(-1.1, 1.1, 221)),
        "tendon_fl": (osim.TendonForceLengthCurve(), linspace(0.99, 1.07, 161)),
    }
    rows = []
    for name, (c, xs) in curves.items():
        for x in xs:
            rows.append([name, fmt(x), fmt(c.calcValue(x)), fmt(c.calcDerivative(x, 1)),
                         fmt(c.calcDerivative(x, 2))])
    write("millard_curves.csv", ["curve", "x", "value", "d1", "d2"], rows)


def first_order_activation():
    m = osim.MuscleFirstOrderActivationDynamicModel()
    m.set_activation_time_constant(0.015)
    m.set_deactivation_time_constant(0.050)
    m.set_minimum_activation(0.01)
    m.finalizeFromProperties()
    rows = []
    for a in linspace(0.0, 1.0, 21):
        for u in linspace(0.0, 1.0, 11):
            rows.append([a, u, m.calcDerivative(a, u)])
    write("first_order_activation.csv", ["activation", "excitation", "dadt"], rows)


# poses: (coordinate name -> value in rad); speeds only used by the De Groote equilibria
POSES = [
    ("default", {}, {}),
    ("flexed", {"hip_flexion_r": 0.5, "knee_angle_r": -0.8, "ankle_angle_r": 0.2,
                "hip_flexion_l": -0.2, "knee_angle_l": -0.3, "ankle_angle_l": -0.3},
     {"hip_flexion_r": 1.0, "knee_angle_r": -2.0, "ankle_angle_r": 1.5,
      "hip_flexion_l": -1.5, "knee_angle_l": 2.0, "ankle_angle_l": -1.0}),
]
ACTIVATIONS = [0.01, 0.3, 1.0]


def set_pose(model, state, values, speeds, use_speeds):
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        c.setValue(state, c.getDefaultValue(), False)
        c.setSpeedValue(state, 0.0)
    for k, v in values.items():
        cs.get(k).setValue(state, v, False)
    if use_speeds:
        for k, v in speeds.items():
            cs.get(k).setSpeedValue(state, v)
    model.assemble(state)
    model.realizeVelocity(state)


def equilibria(model, kind, use_speeds):
    state = model.initSystem()
    muscles = model.getMuscles()
    rows = []
    for pose, values, speeds in POSES:
        for a in ACTIVATIONS:
            set_pose(model, state, values, speeds, use_speeds)
            for i in range(muscles.getSize()):
                muscles.get(i).setActivation(state, a)
            model.equilibrateMuscles(state)
            model.realizeDynamics(state)
            for i in range(muscles.getSize()):
                m = muscles.get(i)
                # 12 significant digits: rounding <= 5e-12 relative, far below the 1e-6 tests
                rows.append([m.getName(), pose] + ["%.12g" % v for v in [
                    m.getActivation(state), m.getLength(state), m.getLengtheningSpeed(state),
                    m.getFiberLength(state), m.getTendonForce(state),
                    m.getPennationAngle(state), m.getActiveForceLengthMultiplier(state),
                    m.getPassiveForceMultiplier(state)]])
    write(f"gait2392_{kind}_equilibrium.csv",
          ["muscle", "pose", "activation", "musculotendon_length", "musculotendon_speed",
           "fiber_length", "tendon_force", "pennation_angle",
           "active_force_length_multiplier", "passive_force_multiplier"], rows)
    return model


def thelen_force_velocity(model):
    """Thelen's force-velocity relation as OpenSim evaluates it (calcFiberVelocityInfo): with
    the fibre length state set so that the tendon strain is 0.2, 0.8 or 1.5 times
    FmaxTendonStrain, f_V = (f_SE/cos(alpha) - f_PE)/(a f_L) and the normalised fibre velocity
    is Thelen's calcdlceN(a, f_L, a f_L f_V), covering the concentric, eccentric and both
    extrapolated regions."""
    state = model.initSystem()
    muscles = model.getMuscles()
    rows = []
    for i in range(muscles.getSize()):
        m = osim.Thelen2003Muscle.safeDownCast(muscles.get(i))
        lsl, h = m.getTendonSlackLength(), m.getOptimalFiberLength() * math.sin(
            m.getPennationAngleAtOptimalFiberLength())
        for strain in (0.2, 0.8, 1.5):
            for a in (0.05, 0.4, 1.0):
                m.setActivation(state, a)
                along = m.getLength(state) - lsl * (1.0 + strain * m.get_FmaxTendonStrain())
                m.setFiberLength(state, math.sqrt(along * along + h * h))
                model.realizeVelocity(state)
                if m.getFiberLength(state) <= 1.05 * m.getMinimumFiberLength():
                    continue
                rows.append([m.getName(), fmt(m.getActivation(state)),
                             fmt(m.getForceVelocityMultiplier(state)),
                             fmt(m.getNormalizedFiberVelocity(state))])
    write("gait2392_thelen_force_velocity.csv",
          ["muscle", "activation", "force_velocity_multiplier", "norm_fiber_velocity"], rows)


def replace_muscles(model, make):
    """Replace every Thelen2003Muscle by the muscle `make()` returns, with the same name, path
    and the five core parameters (F0, l0M, lsT, alpha0, vmax); curve properties keep the new
    class's OpenSim defaults."""
    model.finalizeFromProperties()
    fs = model.updForceSet()
    names = [model.getMuscles().get(i).getName() for i in range(model.getMuscles().getSize())]
    for n in names:
        t = osim.Thelen2003Muscle.safeDownCast(fs.get(n))
        d = make()
        d.setName(n)
        d.set_max_isometric_force(t.getMaxIsometricForce())
        d.set_optimal_fiber_length(t.getOptimalFiberLength())
        d.set_tendon_slack_length(t.getTendonSlackLength())
        d.set_pennation_angle_at_optimal(t.getPennationAngleAtOptimalFiberLength())
        d.set_max_contraction_velocity(t.getMaxContractionVelocity())
        d.set_path(t.get_path())
        fs.remove(fs.getIndex(n))
        model.addForce(d)
    model.finalizeFromProperties()
    return model


def gait2392(path):
    model = osim.Model(path)
    model.finalizeFromProperties()
    rows = []
    ms = model.getMuscles()
    for i in range(ms.getSize()):
        m = osim.Thelen2003Muscle.safeDownCast(ms.get(i))
        rows.append([m.getName(), fmt(m.getMaxIsometricForce()), fmt(m.getOptimalFiberLength()),
                     fmt(m.getTendonSlackLength()), fmt(m.getPennationAngleAtOptimalFiberLength()),
                     fmt(m.getMaxContractionVelocity()), fmt(m.get_FmaxTendonStrain()),
                     fmt(m.get_FmaxMuscleStrain()), fmt(m.get_KshapeActive()),
                     fmt(m.get_KshapePassive()), fmt(m.get_Af()), fmt(m.get_Flen()),
                     fmt(m.get_fv_linear_extrap_threshold()), fmt(m.get_maximum_pennation_angle()),
                     fmt(m.get_activation_time_constant()), fmt(m.get_deactivation_time_constant()),
                     fmt(m.get_minimum_activation())])
    write("gait2392_muscles.csv",
          ["muscle", "max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
           "pennation_angle_at_optimal", "max_contraction_velocity", "FmaxTendonStrain",
           "FmaxMuscleStrain", "KshapeActive", "KshapePassive", "Af", "Flen",
           "fv_linear_extrap_threshold", "maximum_pennation_angle", "activation_time_constant",
           "deactivation_time_constant", "minimum_activation"], rows)

    equilibria(osim.Model(path), "thelen", False)
    thelen_force_velocity(osim.Model(path))

    dg = replace_muscles(osim.Model(path), osim.DeGrooteFregly2016Muscle)
    m = osim.DeGrooteFregly2016Muscle.safeDownCast(dg.getMuscles().get(0))
    # the replaced muscles keep OpenSim's De Groote defaults for the curve properties
    assert m.get_tendon_strain_at_one_norm_force() == 0.049
    assert m.get_passive_fiber_strain_at_one_norm_force() == 0.6
    assert m.get_active_force_width_scale() == 1.0
    assert m.get_fiber_damping() == 0.0
    assert not m.get_ignore_tendon_compliance()
    equilibria(dg, "degroote", True)

    def millard():
        m = osim.Millard2012EquilibriumMuscle()
        # the classic (undamped) Hill model keeps the ActiveForceLengthCurve default minimum
        # value 0.1 and minimum activation 0.01; with damping OpenSim resets both to 0
        m.set_fiber_damping(0.0)
        return m

    mi = replace_muscles(osim.Model(path), millard)
    m = osim.Millard2012EquilibriumMuscle.safeDownCast(mi.getMuscles().get(0))
    assert m.get_fiber_damping() == 0.0
    assert m.get_minimum_activation() == 0.01
    assert m.get_ActiveForceLengthCurve().get_minimum_value() == 0.1
    assert abs(m.get_maximum_pennation_angle() - math.acos(0.1)) < 1e-15
    # Millard's equilibrium initialisation is static (fibre and tendon velocity zero)
    equilibria(mi, "millard", False)


def main():
    # OpenSim would otherwise write opensim.log next to the model (in the shared data folder)
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("warn")
    os.makedirs(OUT, exist_ok=True)
    print("opensim", osim.GetVersionAndDate())
    degroote_curves()
    millard_curves()
    first_order_activation()
    gait2392(sys.argv[1] if len(sys.argv) > 1 else MODEL)


if __name__ == "__main__":
    main()
