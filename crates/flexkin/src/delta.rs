//! Delta robot kinematics, rigid and flexible (paper §3, eq. 33–34, 41–42; DESIGN.md §3).
