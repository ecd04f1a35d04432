//! The kinematic virtual sensor (paper §2, eq. 3–4, 39).
