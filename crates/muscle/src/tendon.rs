//! Tendon compliance choice.

/// How the tendon is modelled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TendonCompliance {
    /// Inextensible tendon at its slack length: fibre kinematics follow the musculotendon
    /// length directly, and force is affine in activation.
    Rigid,
    /// Elastic tendon following the family's tendon force–strain curve; the fibre length is
    /// found by the force equilibrium of [`crate::Musculotendon::equilibrium`]. (Default.)
    #[default]
    Compliant,
}
