//! A set of musculotendon units evaluated together: the batch API of the optimisers and the
//! whole-body models (one call per time step or optimisation iterate for all muscles).
//!
//! The muscles are validated once, when the set is built; each batch call checks only its
//! states (finite, activation in [0, 1], l_MT > lₛᵀ — the same checks, and the same typed
//! errors naming the muscle, as the per-muscle functions), writes into caller-owned slices
//! and allocates nothing.
//!
//! The De Groote muscles (the default family) are also stored as a structure of arrays and
//! evaluated four at a time by the kernels of [`crate::batch`]: vectorised exponentials and
//! logarithms, and a lane-parallel Newton iteration for the equilibria. Their results agree
//! with the per-muscle functions to rounding (`tests/batch.rs`: rigid-tendon forces and
//! affine maps to 1e−12 relative, equilibrium fibre lengths to the solver tolerance), not bit
//! for bit. Thelen and Millard muscles run the per-muscle functions.

use crate::batch::{DeGrooteColumns, Inputs, warm_guess};
use crate::{
    CurveFamily, Equilibrium, EquilibriumSettings, ForceAffine, MuscleError, Musculotendon,
    MusculotendonSpec,
};

/// Validated musculotendon units stored contiguously, with batch evaluation into
/// caller-owned output slices.
///
/// Slices are indexed like [`MuscleSet::muscles`]. A call with an invalid state stops at the
/// first muscle whose state is invalid and returns that muscle's error; outputs of the
/// muscles before it are written, the rest are left as they were. If equilibria do not
/// converge, the error is the first such muscle's; the outputs of all other muscles are
/// written.
///
/// ```
/// use muscle::{CurveFamily, Equilibrium, EquilibriumSettings, MuscleParameters, MuscleSet,
///     Musculotendon};
/// let set = MuscleSet::new(vec![
///     Musculotendon::new("soleus_r", MuscleParameters::default(), CurveFamily::default())?,
///     Musculotendon::new("tib_ant_r", MuscleParameters::default(), CurveFamily::default())?,
/// ]);
/// let (lengths, speeds, activations) = ([0.30, 0.31], [0.0, -0.1], [0.5, 0.2]);
/// let mut forces = [0.0; 2];
/// set.rigid_tendon_forces(&lengths, &speeds, &activations, &mut forces)?;
/// assert!((forces[0] - 1000.0 * (0.5 + 0.018_228_8)).abs() < 1e-3);
/// let mut states = vec![Equilibrium::default(); 2];
/// let settings = EquilibriumSettings::default();
/// set.equilibria(&lengths, &speeds, &activations, &settings, &mut states)?;
/// // next instant: warm start from the previous solution
/// set.equilibria_from(&[0.3001, 0.3099], &speeds, &activations, &settings, &mut states)?;
/// # Ok::<(), muscle::MuscleError>(())
/// ```
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "Vec<Musculotendon>", into = "Vec<Musculotendon>")]
pub struct MuscleSet {
    muscles: Vec<Musculotendon>,
    /// The De Groote muscles as a structure of arrays (derived from `muscles`).
    degroote: DeGrooteColumns,
    /// Indices of the muscles of other families, evaluated one by one.
    others: Vec<usize>,
    /// Tendon slack length of every muscle (m), for the state checks.
    tendon_slack_lengths: Vec<f64>,
}

impl PartialEq for MuscleSet {
    /// Sets are equal when their muscles are (everything else derives from them).
    fn eq(&self, other: &Self) -> bool {
        self.muscles == other.muscles
    }
}

impl From<Vec<Musculotendon>> for MuscleSet {
    fn from(muscles: Vec<Musculotendon>) -> Self {
        Self::new(muscles)
    }
}

impl From<MuscleSet> for Vec<Musculotendon> {
    fn from(set: MuscleSet) -> Self {
        set.muscles
    }
}

/// A De Groote kernel call, run inside [`pulp::Arch::dispatch`]: compiled for the widest
/// instruction set the processor has, so that the lane loops become vector instructions.
enum Kernel<'a> {
    RigidForces(Inputs<'a>, &'a mut [f64]),
    Affines(Inputs<'a>, &'a mut [ForceAffine]),
    Equilibria {
        muscles: &'a [Musculotendon],
        inputs: Inputs<'a>,
        settings: &'a EquilibriumSettings,
        warm: bool,
        states: &'a mut [Equilibrium],
    },
}

/// A [`Kernel`] with the columns it runs on.
struct Dispatched<'a>(&'a DeGrooteColumns, Kernel<'a>);

impl pulp::WithSimd for Dispatched<'_> {
    type Output = Option<(usize, MuscleError)>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        let Self(columns, kernel) = self;
        match kernel {
            Kernel::RigidForces(inputs, forces) => {
                columns.rigid_tendon_forces(inputs, forces);
                None
            }
            Kernel::Affines(inputs, maps) => {
                columns.force_affines(inputs, maps);
                None
            }
            Kernel::Equilibria {
                muscles,
                inputs,
                settings,
                warm,
                states,
            } => columns.equilibria(muscles, inputs, settings, warm, states),
        }
    }
}

impl MuscleSet {
    /// A set of already validated muscles.
    #[must_use]
    pub fn new(muscles: Vec<Musculotendon>) -> Self {
        let others = muscles
            .iter()
            .enumerate()
            .filter(|(_, m)| !matches!(m.curves(), CurveFamily::DeGroote(_)))
            .map(|(i, _)| i)
            .collect();
        Self {
            degroote: DeGrooteColumns::of(&muscles),
            others,
            tendon_slack_lengths: muscles
                .iter()
                .map(|m| m.parameters().tendon_slack_length)
                .collect(),
            muscles,
        }
    }

    /// Validates every description ([`Musculotendon::from_spec`]).
    ///
    /// # Errors
    /// The first invalid muscle's error, naming it.
    pub fn from_specs(
        specs: impl IntoIterator<Item = MusculotendonSpec>,
    ) -> Result<Self, MuscleError> {
        Ok(Self::new(
            specs
                .into_iter()
                .map(Musculotendon::from_spec)
                .collect::<Result<_, _>>()?,
        ))
    }

    /// The muscles, in slice order.
    #[must_use]
    pub fn muscles(&self) -> &[Musculotendon] {
        &self.muscles
    }

    /// Number of muscles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.muscles.len()
    }

    /// Whether the set has no muscle.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.muscles.is_empty()
    }

    /// Checks that a batch slice has one entry per muscle.
    fn check_len(&self, quantity: &'static str, got: usize) -> Result<(), MuscleError> {
        if got == self.muscles.len() {
            Ok(())
        } else {
            Err(MuscleError::BatchLength {
                quantity,
                expected: self.muscles.len(),
                got,
            })
        }
    }

    /// Checks the slice lengths of a (lengths, speeds, activations) call.
    fn check_states(
        &self,
        lengths: &[f64],
        speeds: &[f64],
        activations: Option<&[f64]>,
        outputs: usize,
    ) -> Result<(), MuscleError> {
        self.check_len("musculotendon_lengths", lengths.len())?;
        self.check_len("musculotendon_speeds", speeds.len())?;
        if let Some(a) = activations {
            self.check_len("activations", a.len())?;
        }
        self.check_len("outputs", outputs)
    }

    /// Whether every state passes the per-muscle state check (finite, activation in [0, 1],
    /// l_MT > lₛᵀ), in one branch-free pass. If not, the call runs the per-muscle functions,
    /// which stop at the first invalid state with its typed error.
    fn states_valid(&self, lengths: &[f64], speeds: &[f64], activations: Option<&[f64]>) -> bool {
        let lengths_ok = lengths
            .iter()
            .zip(speeds)
            .zip(&self.tendon_slack_lengths)
            .fold(true, |ok, ((&l, &v), &slack)| {
                ok & l.is_finite() & v.is_finite() & (l > slack)
            });
        let activations_ok =
            activations.is_none_or(|a| a.iter().fold(true, |ok, a| ok & (0.0..=1.0).contains(a)));
        lengths_ok & activations_ok
    }

    /// Runs `kernel` on the De Groote muscles.
    fn dispatch(&self, kernel: Kernel<'_>) -> Option<(usize, MuscleError)> {
        if self.degroote.is_empty() {
            return None;
        }
        pulp::Arch::new().dispatch(Dispatched(&self.degroote, kernel))
    }

    /// `outputs[i] = per_muscle(muscle i)` for the muscles `indices`, stopping at the first
    /// error.
    fn per_muscle<T>(
        &self,
        indices: impl IntoIterator<Item = usize>,
        outputs: &mut [T],
        per_muscle: impl Fn(&Musculotendon, usize) -> Result<T, MuscleError>,
    ) -> Result<(), MuscleError> {
        for i in indices {
            outputs[i] = per_muscle(&self.muscles[i], i)?;
        }
        Ok(())
    }

    /// Rigid-tendon forces (N) of every muscle, [`Musculotendon::rigid_tendon_force`].
    ///
    /// # Errors
    /// [`MuscleError::BatchLength`] if a slice does not have one entry per muscle; otherwise
    /// as [`Musculotendon::rigid_tendon_force`] for the first muscle that fails.
    pub fn rigid_tendon_forces(
        &self,
        musculotendon_lengths: &[f64],
        musculotendon_speeds: &[f64],
        activations: &[f64],
        forces: &mut [f64],
    ) -> Result<(), MuscleError> {
        let (l, v, a) = (musculotendon_lengths, musculotendon_speeds, activations);
        self.check_states(l, v, Some(a), forces.len())?;
        let force = |m: &Musculotendon, i: usize| m.rigid_tendon_force(l[i], v[i], a[i]);
        if !self.states_valid(l, v, Some(a)) {
            return self.per_muscle(0..self.len(), forces, force);
        }
        let inputs = Inputs {
            lengths: l,
            speeds: v,
            activations: Some(a),
        };
        self.dispatch(Kernel::RigidForces(inputs, forces));
        self.per_muscle(self.others.iter().copied(), forces, force)
    }

    /// The affine maps a ↦ F of every muscle ([`Musculotendon::force_affine`]), the rows of
    /// static optimisation.
    ///
    /// # Errors
    /// As [`MuscleSet::rigid_tendon_forces`].
    pub fn force_affines(
        &self,
        musculotendon_lengths: &[f64],
        musculotendon_speeds: &[f64],
        maps: &mut [ForceAffine],
    ) -> Result<(), MuscleError> {
        let (l, v) = (musculotendon_lengths, musculotendon_speeds);
        self.check_states(l, v, None, maps.len())?;
        let affine = |m: &Musculotendon, i: usize| m.force_affine(l[i], v[i]);
        if !self.states_valid(l, v, None) {
            return self.per_muscle(0..self.len(), maps, affine);
        }
        let inputs = Inputs {
            lengths: l,
            speeds: v,
            activations: None,
        };
        self.dispatch(Kernel::Affines(inputs, maps));
        self.per_muscle(self.others.iter().copied(), maps, affine)
    }

    /// Maximum tensions (N) of every muscle ([`Musculotendon::max_tension`]), the upper
    /// bounds of the whole-body tension LP.
    ///
    /// # Errors
    /// As [`MuscleSet::rigid_tendon_forces`].
    pub fn max_tensions(
        &self,
        musculotendon_lengths: &[f64],
        musculotendon_speeds: &[f64],
        tensions: &mut [f64],
    ) -> Result<(), MuscleError> {
        let (l, v) = (musculotendon_lengths, musculotendon_speeds);
        self.check_states(l, v, None, tensions.len())?;
        let tension = |m: &Musculotendon, i: usize| m.max_tension(l[i], v[i]);
        if !self.states_valid(l, v, None) {
            return self.per_muscle(0..self.len(), tensions, tension);
        }
        let inputs = Inputs {
            lengths: l,
            speeds: v,
            activations: None,
        };
        self.dispatch(Kernel::RigidForces(inputs, tensions));
        self.per_muscle(self.others.iter().copied(), tensions, tension)
    }

    /// Compliant-tendon equilibria of every muscle from a cold start
    /// ([`Musculotendon::equilibrium_with`]).
    ///
    /// # Errors
    /// As [`MuscleSet::rigid_tendon_forces`], and [`MuscleError::NoConvergence`] with the
    /// residual for the first muscle whose solve hits the iteration cap.
    pub fn equilibria(
        &self,
        musculotendon_lengths: &[f64],
        musculotendon_speeds: &[f64],
        activations: &[f64],
        settings: &EquilibriumSettings,
        states: &mut [Equilibrium],
    ) -> Result<(), MuscleError> {
        self.solve_equilibria(
            musculotendon_lengths,
            musculotendon_speeds,
            activations,
            settings,
            false,
            states,
        )
    }

    /// Compliant-tendon equilibria warm-started from the solutions already in `states` (the
    /// previous instant's), overwritten with the new ones ([`Musculotendon::equilibrium_from`]).
    ///
    /// The guess keeps the previous tendon length, so a change of musculotendon length goes
    /// to the fibre: the tendon is the stiffer element at all but the lowest forces, and this
    /// predictor beats keeping the fibre length (1 mm steps on the bench sample). An entry
    /// without a previous solution (e.g. [`Equilibrium::default`], tendon length 0) or whose
    /// guess is infeasible is solved from a cold start.
    ///
    /// # Errors
    /// As [`MuscleSet::equilibria`].
    pub fn equilibria_from(
        &self,
        musculotendon_lengths: &[f64],
        musculotendon_speeds: &[f64],
        activations: &[f64],
        settings: &EquilibriumSettings,
        states: &mut [Equilibrium],
    ) -> Result<(), MuscleError> {
        self.solve_equilibria(
            musculotendon_lengths,
            musculotendon_speeds,
            activations,
            settings,
            true,
            states,
        )
    }

    /// [`MuscleSet::equilibria`] (`warm` false) and [`MuscleSet::equilibria_from`].
    fn solve_equilibria(
        &self,
        lengths: &[f64],
        speeds: &[f64],
        activations: &[f64],
        settings: &EquilibriumSettings,
        warm: bool,
        states: &mut [Equilibrium],
    ) -> Result<(), MuscleError> {
        let (l, v, a) = (lengths, speeds, activations);
        self.check_states(l, v, Some(a), states.len())?;
        let solve = |m: &Musculotendon, i: usize, previous: &Equilibrium| {
            if warm {
                m.equilibrium_from(l[i], v[i], a[i], warm_guess(m, l[i], previous), settings)
            } else {
                m.equilibrium_with(l[i], v[i], a[i], settings)
            }
        };
        if !self.states_valid(l, v, Some(a)) {
            for (i, m) in self.muscles.iter().enumerate() {
                states[i] = solve(m, i, &states[i])?;
            }
            return Ok(());
        }
        let inputs = Inputs {
            lengths: l,
            speeds: v,
            activations: Some(a),
        };
        let mut first_error = self.dispatch(Kernel::Equilibria {
            muscles: &self.muscles,
            inputs,
            settings,
            warm,
            states,
        });
        for &i in &self.others {
            match solve(&self.muscles[i], i, &states[i]) {
                Ok(eq) => states[i] = eq,
                Err(e) => {
                    if first_error.as_ref().is_none_or(|(k, _)| i < *k) {
                        first_error = Some((i, e));
                    }
                }
            }
        }
        first_error.map_or(Ok(()), |(_, e)| Err(e))
    }
}
