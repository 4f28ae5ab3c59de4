//! The one shape of an out-of-range configuration value,
//! [`ServoError::InvalidConfig`]: made by [`invalid`], checked by
//! [`require`] and [`positive`], for every servo's `validate`.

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
        assert!(require(true, "v", f64::NAN, "x").is_ok());
        assert!(require(false, "v", 2.0, "x").is_err());
    }
}
