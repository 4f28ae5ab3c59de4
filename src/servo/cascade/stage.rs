//! The stages of the cascade (Fig. 10).

use super::*;

/// The four stages of Fig. 10, in their order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Stage {
    /// r<sub>x</sub>, r<sub>y</sub>: the view from the goal's perspective
    /// (a → b).
    Perspective,
    /// x and y (b → c).
    Translation,
    /// θ about the tool axis (c → d).
    Rotation,
    /// z, the height over the table (d → e).
    Height,
}

impl Stage {
    /// All four, in the order of Fig. 10.
    pub const ALL: [Stage; 4] = [
        Stage::Perspective,
        Stage::Translation,
        Stage::Rotation,
        Stage::Height,
    ];

    /// The stage's name in reports (`"perspective"`, `"x/y"`, `"θ"`,
    /// `"height"`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Perspective => "perspective",
            Stage::Translation => "x/y",
            Stage::Rotation => "θ",
            Stage::Height => "height",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
