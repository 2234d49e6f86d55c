//! The one approximate-equality helper of the test suite: it prints expected, actual and difference.

/// Asserts |actual − expected| ≤ tol, naming `what` and printing all three numbers on failure.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
    let diff = (actual - expected).abs();
    assert!(
        diff <= tol,
        "{what}: expected {expected:.12e}, got {actual:.12e}, difference {diff:.3e} > tolerance {tol:.1e}"
    );
}
