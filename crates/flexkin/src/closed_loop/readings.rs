//! What the robot measures: the sensing arrangement, the joint readings, the channels.

use core::fmt;
use core::str::FromStr;

/// Which joint angles the robot measures (docs/design.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrangement {
    /// (A) one encoder per link at the platform joint, reading `φ_i` about the arm's `y`
    /// (the paper's placement, as a real encoder reads it).
    PlatformJoint,
    /// (A′) one encoder per link at the elbow, reading `q_na,i` (mounted near the base, cheaper
    /// to wire than the platform joint). The elbow is the link's pinned root, so `q_na` turns
    /// with the root tangent: relative to the chord (fixed by the motors to first order) it reads
    /// the root slope `π a₁ / L` of the first pinned-pinned mode, as A reads the tip slope.
    Elbow,
    /// (B) encoders at the platform joint (`φ_i`) and at the elbow (`q_na,i`).
    PlatformAndElbow,
    /// (C) the paper's idealised input: the root-tangent-relative tip slope `θ_i` itself.
    RootTangentSlope,
    /// (D) one platform encoder per link (`φ_i`, as A) and a platform IMU: the platform's
    /// rotation vector `ρ` from the IMU's attitude ([`JointReadings::platform_rotation`],
    /// [`crate::imu`]). One mode per link: 15 unknowns, least squares; two: 18 × 18. Bending
    /// about link i's axis tilts the platform by `θ_i sin α_i` (module docs), so the two-mode
    /// sensor cannot separate link i's modes as `α_i → 0` (the TCP in arm i's vertical plane)
    /// and says so through its condition estimate.
    PlatformJointAndImu,
    /// (E) the motor encoders and the platform IMU only (no passive-joint encoder, as on an
    /// industrial Delta): `ρ` is the only reading of the links' bending, one mode per link. The
    /// platform tilts by `θ_i sin α_i` per arm, so at `α_i = 0` — the TCP in arm i's vertical
    /// plane; on every arm at once on the robot's axis — link i's bending does not tilt the
    /// platform: the loop is singular there and the sensor refuses
    /// ([`super::LoopError::Singular`]) or flags ([`super::SampleStatus::IllConditioned`])
    /// instead of guessing. Near those planes (every time the TCP crosses one) the errors of
    /// `ρ` are amplified by `1/sin α_i`.
    Imu,
}

impl Arrangement {
    /// Every arrangement, in the order A, A′, B, C, D, E.
    pub const ALL: [Self; 6] = [
        Self::PlatformJoint,
        Self::Elbow,
        Self::PlatformAndElbow,
        Self::RootTangentSlope,
        Self::PlatformJointAndImu,
        Self::Imu,
    ];

    /// The text name: `platform-joint`, `elbow`, `platform-and-elbow`, `root-tangent-slope`,
    /// `platform-joint-and-imu`, `imu`.
    pub fn name(self) -> &'static str {
        match self {
            Self::PlatformJoint => "platform-joint",
            Self::Elbow => "elbow",
            Self::PlatformAndElbow => "platform-and-elbow",
            Self::RootTangentSlope => "root-tangent-slope",
            Self::PlatformJointAndImu => "platform-joint-and-imu",
            Self::Imu => "imu",
        }
    }

    /// The letter of docs/design.md §4: `A`, `A′`, `B`, `C`, `D`, `E` (parsed also as ASCII
    /// `A'`).
    pub fn letter(self) -> &'static str {
        match self {
            Self::PlatformJoint => "A",
            Self::Elbow => "A′",
            Self::PlatformAndElbow => "B",
            Self::RootTangentSlope => "C",
            Self::PlatformJointAndImu => "D",
            Self::Imu => "E",
        }
    }

    /// Whether the platform's rotation is measured (by the IMU: D, E) rather than solved.
    pub fn measures_platform_rotation(self) -> bool {
        matches!(self, Self::PlatformJointAndImu | Self::Imu)
    }

    pub(super) fn unknowns(self, modes: usize) -> usize {
        let platform = if self.measures_platform_rotation() {
            3
        } else {
            6
        };
        platform
            + 3 * match self {
                Self::PlatformJoint | Self::Elbow | Self::PlatformJointAndImu => 3 + modes,
                Self::PlatformAndElbow => 2 + modes,
                Self::RootTangentSlope => 4,
                Self::Imu => 4 + modes,
            }
    }
}

impl fmt::Display for Arrangement {
    /// The text name ([`Arrangement::name`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A text that names no [`Arrangement`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownArrangement;

impl fmt::Display for UnknownArrangement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(
            "an arrangement is 'A' / 'platform-joint', 'A′' (or \"A'\") / 'elbow', 'B' / \
             'platform-and-elbow', 'C' / 'root-tangent-slope', 'D' / 'platform-joint-and-imu' \
             or 'E' / 'imu' (case-insensitive, '_' or ' ' for '-')",
        )
    }
}

impl core::error::Error for UnknownArrangement {}

impl FromStr for Arrangement {
    type Err = UnknownArrangement;

    /// The letter (`A`, `A′` or `A'`, `B`, `C`, `D`, `E`) or the name ([`Arrangement::name`]),
    /// case-insensitive, with `_` or a space accepted for `-`, surrounding white space ignored.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let t = text.trim();
        let same = |name: &str| {
            t.len() == name.len()
                && t.bytes().zip(name.bytes()).all(|(a, b)| {
                    let a = match a.to_ascii_lowercase() {
                        b'_' | b' ' => b'-',
                        c => c,
                    };
                    a == b
                })
        };
        Self::ALL
            .into_iter()
            .find(|a| {
                same(a.name())
                    || t.eq_ignore_ascii_case(a.letter())
                    || (*a == Self::Elbow && t.eq_ignore_ascii_case("A'"))
            })
            .ok_or(UnknownArrangement)
    }
}

/// One value per link of what the robot measures, in rad (or the rates / accelerations of
/// these, rad/s, rad/s²). Only the fields the [`Arrangement`] uses are read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointReadings {
    /// Motor angles `q_a,i` (always used).
    pub motor: [f64; 3],
    /// Platform-joint angles `φ_i` about the arm's `y` (A, B); rigid value `q_a + q_na`.
    pub platform: [f64; 3],
    /// Elbow angles `q_na,i` (A′, B).
    pub elbow: [f64; 3],
    /// Root-tangent-relative tip slopes `θ_i` (C).
    pub tip_slope: [f64; 3],
    /// The platform's rotation vector `ρ` (axis · angle, rad, world frame; zero for a rigid
    /// robot) from the platform IMU's attitude (D, E), as [`super::LoopEstimate::platform_rotation`].
    /// Its rate and acceleration are `ρ̇`, `ρ̈` — not the gyroscope's body rate:
    /// [`crate::imu::rotation_vector_rates`] converts.
    pub platform_rotation: [f64; 3],
}

/// One measured joint channel: which reading and which link (0, 1, 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    /// Which reading of [`JointReadings`].
    pub reading: Reading,
    /// Link index 0, 1, 2.
    pub link: usize,
}

/// The fields of [`JointReadings`], as channel kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Reading {
    /// Motor angle `q_a,i`.
    Motor,
    /// Platform-joint angle `φ_i`.
    Platform,
    /// Elbow angle `q_na,i`.
    Elbow,
    /// Root-tangent tip slope `θ_i`.
    TipSlope,
    /// Platform rotation vector component ([`Channel::link`] is the axis: 0 x, 1 y, 2 z).
    PlatformRotation,
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.reading {
            Reading::Motor => "motor",
            Reading::Platform => "platform",
            Reading::Elbow => "elbow",
            Reading::TipSlope => "tip_slope",
            Reading::PlatformRotation => {
                let axis = ["x", "y", "z"].get(self.link).copied().unwrap_or("?");
                return write!(f, "platform_rotation channel, axis {axis}");
            }
        };
        write!(f, "{name} channel of link {}", self.link + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrangement_names_round_trip_and_the_adapters_spellings_parse() {
        for a in Arrangement::ALL {
            let name = std::format!("{a}");
            assert_eq!(name.parse::<Arrangement>(), Ok(a));
            assert_eq!(a.letter().parse::<Arrangement>(), Ok(a));
            assert_eq!(a.letter().to_lowercase().parse(), Ok(a));
        }
        assert_eq!(
            " Platform_And Elbow ".parse(),
            Ok(Arrangement::PlatformAndElbow)
        );
        assert_eq!("a'".parse(), Ok(Arrangement::Elbow));
        assert_eq!(
            "ROOT-TANGENT-SLOPE".parse(),
            Ok(Arrangement::RootTangentSlope)
        );
        assert_eq!("d".parse(), Ok(Arrangement::PlatformJointAndImu));
        assert_eq!(" IMU ".parse(), Ok(Arrangement::Imu));
        for bad in [
            "",
            "F",
            "platform",
            "a1",
            "platform-joint-x",
            "A''",
            "elbows",
        ] {
            assert_eq!(
                bad.parse::<Arrangement>(),
                Err(UnknownArrangement),
                "{bad:?}"
            );
        }
    }
}
