//! The simulation's errors, on the ground floor so that scenes and simulations share them.

/// What can go wrong loading or running a model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// MuJoCo refused the MJCF text (its compiler message is kept), or a model file is
    /// missing.
    #[error("MuJoCo could not load the model: {0}")]
    Load(String),
    /// A posture that does not fit the hand.
    #[error("bad posture: {0}")]
    Posture(String),
}
