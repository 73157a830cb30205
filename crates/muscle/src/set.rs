//! A set of musculotendon units evaluated together: the batch API of the optimisers and the
//! whole-body models (one call per time step or optimisation iterate for all muscles).
//!
//! The muscles are validated once, when the set is built; each batch call checks only its
//! states (finite, activation in [0, 1], l_MT > lₛᵀ — the same checks, and the same typed
//! errors naming the muscle, as the per-muscle functions), writes into caller-owned slices
//! and allocates nothing. Every result is bit-identical to the per-muscle function of the
//! same muscle (the batch runs the same kernels), so the per-muscle tests and OpenSim
//! comparisons carry over; `tests/batch.rs` checks the identity.

use crate::{
    Equilibrium, EquilibriumSettings, ForceAffine, MuscleError, Musculotendon, MusculotendonSpec,
};

/// Validated musculotendon units stored contiguously, with batch evaluation into
/// caller-owned output slices.
///
/// Slices are indexed like [`MuscleSet::muscles`]. A call stops at the first muscle whose
/// state is invalid (or whose equilibrium does not converge) and returns that muscle's error;
/// outputs of the muscles before it are written, the rest are left as they were.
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
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct MuscleSet {
    muscles: Vec<Musculotendon>,
}

impl From<Vec<Musculotendon>> for MuscleSet {
    fn from(muscles: Vec<Musculotendon>) -> Self {
        Self::new(muscles)
    }
}

impl MuscleSet {
    /// A set of already validated muscles.
    #[must_use]
    pub fn new(muscles: Vec<Musculotendon>) -> Self {
        Self { muscles }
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
        self.check_states(
            musculotendon_lengths,
            musculotendon_speeds,
            Some(activations),
            forces.len(),
        )?;
        for ((((m, &l), &v), &a), f) in self
            .muscles
            .iter()
            .zip(musculotendon_lengths)
            .zip(musculotendon_speeds)
            .zip(activations)
            .zip(forces)
        {
            *f = m.rigid_tendon_force(l, v, a)?;
        }
        Ok(())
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
        self.check_states(
            musculotendon_lengths,
            musculotendon_speeds,
            None,
            maps.len(),
        )?;
        for (((m, &l), &v), out) in self
            .muscles
            .iter()
            .zip(musculotendon_lengths)
            .zip(musculotendon_speeds)
            .zip(maps)
        {
            *out = m.force_affine(l, v)?;
        }
        Ok(())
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
        self.check_states(
            musculotendon_lengths,
            musculotendon_speeds,
            None,
            tensions.len(),
        )?;
        for (((m, &l), &v), out) in self
            .muscles
            .iter()
            .zip(musculotendon_lengths)
            .zip(musculotendon_speeds)
            .zip(tensions)
        {
            *out = m.max_tension(l, v)?;
        }
        Ok(())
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
        self.check_states(
            musculotendon_lengths,
            musculotendon_speeds,
            Some(activations),
            states.len(),
        )?;
        for ((((m, &l), &v), &a), out) in self
            .muscles
            .iter()
            .zip(musculotendon_lengths)
            .zip(musculotendon_speeds)
            .zip(activations)
            .zip(states)
        {
            *out = m.equilibrium_with(l, v, a, settings)?;
        }
        Ok(())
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
        self.check_states(
            musculotendon_lengths,
            musculotendon_speeds,
            Some(activations),
            states.len(),
        )?;
        for ((((m, &l), &v), &a), state) in self
            .muscles
            .iter()
            .zip(musculotendon_lengths)
            .zip(musculotendon_speeds)
            .zip(activations)
            .zip(states)
        {
            let along = l - state.tendon_length;
            let guess = if state.tendon_length > 0.0 {
                along.hypot(m.fiber_width())
            } else {
                0.0
            };
            *state = m.equilibrium_from(l, v, a, guess, settings)?;
        }
        Ok(())
    }
}
