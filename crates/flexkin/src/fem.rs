//! Euler–Bernoulli finite-element model of a flexible link (paper §2.2, DESIGN.md §2).
