//! The one shape of an out-of-range configuration value,
//! [`ServoError::InvalidConfig`]: made by [`invalid`], checked by
//! [`require`], [`positive`], [`non_negative`] and [`image_budget`], for
//! every servo's `validate`.

use super::ServoError;

/// [`ServoError::InvalidConfig`]: `name` is `value`, which is not
/// `expected`.
pub(crate) fn invalid(name: &'static str, value: f64, expected: &'static str) -> ServoError {
    ServoError::InvalidConfig {
        name,
        value,
        expected,
    }
}

/// `Ok` where `ok`, else [`invalid`] of `name`'s `value`.
pub(crate) fn require(
    ok: bool,
    name: &'static str,
    value: f64,
    expected: &'static str,
) -> Result<(), ServoError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(name, value, expected))
    }
}

/// [`require`] that `value` is finite and > 0.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), ServoError> {
    require(
        value.is_finite() && value > 0.0,
        name,
        value,
        "finite and > 0",
    )
}

/// [`require`]s `value` finite and at least zero.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), ServoError> {
    require(
        value.is_finite() && value >= 0.0,
        name,
        value,
        "finite and >= 0",
    )
}

/// [`require`]s a run's image budget `max_images` in
/// [1, [`MAX_RUN_IMAGES`](super::MAX_RUN_IMAGES)].
pub(crate) fn image_budget(max_images: usize) -> Result<(), ServoError> {
    require(
        (1..=super::MAX_RUN_IMAGES).contains(&max_images),
        "max_images",
        max_images as f64,
        "in [1, MAX_RUN_IMAGES]",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_finite_positive_value_passes() {
        assert!(positive("v", 1e-300).is_ok());
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                positive("v", v),
                Err(ServoError::InvalidConfig {
                    name: "v",
                    expected: "finite and > 0",
                    ..
                })
            ));
        }
        assert!(non_negative("v", 0.0).is_ok());
        for v in [-1e-300, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                non_negative("v", v),
                Err(ServoError::InvalidConfig {
                    expected: "finite and >= 0",
                    ..
                })
            ));
        }
        assert!(image_budget(1).is_ok() && image_budget(crate::servo::MAX_RUN_IMAGES).is_ok());
        for n in [0, crate::servo::MAX_RUN_IMAGES + 1] {
            assert!(matches!(
                image_budget(n),
                Err(ServoError::InvalidConfig {
                    name: "max_images",
                    ..
                })
            ));
        }
        assert!(require(true, "v", f64::NAN, "x").is_ok());
        assert!(require(false, "v", 2.0, "x").is_err());
    }
}
