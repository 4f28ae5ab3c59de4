//! Parts defined through the public API rather than taken from the
//! catalogue, shared by the tests that grasp and position them.

/// The outline of an L-bracket with 44 × 12 mm and 32 × 12 mm arms,
/// metres, counter-clockwise: asymmetric and non-convex.
pub fn l_bracket_outline() -> Vec<[f64; 2]> {
    vec![
        [-0.022, -0.006],
        [0.022, -0.006],
        [0.022, 0.006],
        [-0.010, 0.006],
        [-0.010, 0.026],
        [-0.022, 0.026],
    ]
}
