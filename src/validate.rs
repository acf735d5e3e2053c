//! Range checks of options structs: each `validate()` returns the first field out of range as a
//! [`FieldError`], which the scenario loader prefixes with the struct's place in the file.

/// An option out of range: the field's path inside its struct and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// The field's dotted path inside its struct, such as `workspace.x`; `within` prefixes it.
    pub field: String,
    /// What is wrong with its value.
    pub message: String,
}

impl FieldError {
    /// An error for `field` with `message`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error, one struct further out: `prefix.field`.
    pub fn within(self, prefix: &str) -> Self {
        Self {
            field: format!("{prefix}.{}", self.field),
            message: self.message,
        }
    }
}

/// `Ok` when `ok`, else the error `field: message`; the message is built only on failure.
fn require(ok: bool, field: &str, message: impl FnOnce() -> String) -> Result<(), FieldError> {
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(field, message()))
    }
}

/// `v` finite and >= 0.
pub fn non_negative(field: &str, v: f64) -> Result<(), FieldError> {
    require(v.is_finite() && v >= 0.0, field, || {
        format!("must be >= 0 and finite, got {v}")
    })
}

/// `v` in `[lo, hi]` (so not NaN).
pub fn within(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    require((lo..=hi).contains(&v), field, || {
        format!("must lie in [{lo}, {hi}], got {v}")
    })
}

/// `v` in `(0, hi]` (so not NaN).
pub fn positive_at_most(field: &str, v: f64, hi: f64) -> Result<(), FieldError> {
    require(v > 0.0 && v <= hi, field, || {
        format!("must lie in (0, {hi}], got {v}")
    })
}

/// A count in `[lo, hi]`.
pub fn count(field: &str, n: usize, lo: usize, hi: usize) -> Result<(), FieldError> {
    require((lo..=hi).contains(&n), field, || {
        format!("must lie in [{lo}, {hi}], got {n}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_refuse_nan_and_name_the_field() {
        assert!(positive_at_most("a", f64::NAN, 1.0).is_err());
        assert!(positive_at_most("a", 0.0, 1.0).is_err());
        assert!(non_negative("a", -0.0).is_ok());
        assert!(non_negative("a", f64::INFINITY).is_err());
        assert!(within("a", f64::NAN, 0.0, 1.0).is_err());
        assert!(positive_at_most("a", 1.0, 1.0).is_ok());
        assert!(count("a", 0, 1, 5).is_err());
        let e = count("n", 9, 1, 5).unwrap_err().within("outer");
        assert_eq!(e.to_string(), "outer.n: must lie in [1, 5], got 9");
    }
}
