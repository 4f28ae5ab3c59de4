//! The overshoot damping of the supervised servo's steps ([`Damping`]).

/// Per degree of freedom, the factor on the controller's command: halved
/// each time the remaining motion changes sign without shrinking to half
/// (an overshoot: the coding is steeper near the goal than the controller
/// learned from the taught box), down to 1/8; back to 1 when the error
/// keeps its sign.
#[derive(Debug, Clone, Copy)]
pub(super) struct Damping {
    pub(super) previous: Option<[f64; 4]>,
    pub(super) factor: [f64; 4],
}

impl Default for Damping {
    fn default() -> Self {
        Self {
            previous: None,
            factor: [1.0; 4],
        }
    }
}

impl Damping {
    /// The factors for a cycle whose remaining motion is `remaining`.
    pub(super) fn after(&mut self, remaining: [f64; 4]) -> [f64; 4] {
        if let Some(previous) = self.previous {
            for i in 0..4 {
                let (now, before) = (remaining[i], previous[i]);
                if now * before < 0.0 && now.abs() > 0.5 * before.abs() {
                    self.factor[i] = (0.5 * self.factor[i]).max(0.125);
                } else if now * before > 0.0 {
                    self.factor[i] = 1.0;
                }
            }
        }
        self.previous = Some(remaining);
        self.factor
    }
}
