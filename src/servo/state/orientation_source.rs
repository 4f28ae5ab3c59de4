//! How the orientation is coded ([`OrientationSource`]), as chosen at
//! teaching time.

use super::*;

/// How the orientation is coded, as chosen at teaching time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OrientationSource {
    /// The moment axis (eq. 10): long parts.
    Axis,
    /// The eigenspace coding (§5): its inputs and the part's symmetry
    /// order.
    Eigen {
        /// The inputs §5.5 chose.
        coding: Coding,
        /// The symmetry order found (the code is unique modulo 2π/n).
        symmetry: u32,
    },
    /// No orientation: the part looks the same at every angle.
    Uncoded,
}

impl std::fmt::Display for OrientationSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OrientationSource::Axis => f.write_str("moment axis"),
            OrientationSource::Eigen { coding, symmetry } => {
                match coding {
                    Coding::SinglePair(p) => write!(f, "PC{}-PC{}", p.first + 1, p.second + 1)?,
                    Coding::CoprimePairs(a, b) => write!(
                        f,
                        "PC{}-PC{} + PC{}-PC{}",
                        a.first + 1,
                        a.second + 1,
                        b.first + 1,
                        b.second + 1
                    )?,
                    Coding::FirstComponents(l) => write!(f, "first {l} PCs")?,
                }
                write!(f, ", {symmetry}-fold")
            }
            OrientationSource::Uncoded => f.write_str("none (round)"),
        }
    }
}
