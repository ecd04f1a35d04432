//! Reference simulator of a flexible Delta robot (rapier multibodies). Knows nothing of the estimator.
