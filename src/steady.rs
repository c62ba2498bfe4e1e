//! The one run-to-steady loop: step something, watch a scalar every few steps, stop when it
//! has settled. The coupler's single-phase start-up, the native fluid's `run_to_steady` and the
//! packed-bed validation all step through it. A bottom-layer helper: it knows no solver.

use anyhow::Result;

/// Where a [`run_to_steady`] loop stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    /// Steps taken.
    pub steps: usize,
    /// The watched value at the last check (NaN before the first).
    pub value: f64,
    /// The value at the check before it; once the loop runs out without settling it equals
    /// `value` (each unsettled check moves `value` into `previous`).
    pub previous: f64,
    /// Whether `settled` held at the last check.
    pub settled: bool,
}

/// Up to `max_steps` calls of `step(state, n)` (n from 0); after every `check_every`-th step
/// `watch(state)` gives the value and the loop ends as soon as `settled(value, previous)` holds
/// (previous: the value at the check before, NaN at the first). An error of `step` or
/// `watch` ends the loop with that error.
pub fn run_to_steady<S: ?Sized>(
    state: &mut S,
    max_steps: usize,
    check_every: usize,
    mut step: impl FnMut(&mut S, usize) -> Result<()>,
    mut watch: impl FnMut(&S) -> Result<f64>,
    settled: impl Fn(f64, f64) -> bool,
) -> Result<Steady> {
    let mut out = Steady {
        steps: 0,
        value: f64::NAN,
        previous: f64::NAN,
        settled: false,
    };
    for n in 0..max_steps {
        step(state, n)?;
        out.steps = n + 1;
        if n % check_every == check_every - 1 {
            out.value = watch(state)?;
            if settled(out.value, out.previous) {
                out.settled = true;
                return Ok(out);
            }
            out.previous = out.value;
        }
    }
    Ok(out)
}

/// The usual criterion: the value changed by at most `tol` (relative) since the last check.
pub fn relative_change_within(tol: f64) -> impl Fn(f64, f64) -> bool {
    move |value, previous| (value - previous).abs() <= tol * value.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_when_the_watched_value_settles() {
        // x halves towards 1 each step: x - 1 = 2^-n.
        let mut x = 2.0f64;
        let s = run_to_steady(
            &mut x,
            1000,
            10,
            |x, _| {
                *x = 1.0 + 0.5 * (*x - 1.0);
                Ok(())
            },
            |x| Ok(*x),
            relative_change_within(1e-9),
        )
        .unwrap();
        assert!(s.settled && s.steps % 10 == 0 && s.steps < 100, "{s:?}");
        assert!((s.value - 1.0).abs() < 1e-8);
    }

    #[test]
    fn runs_out_unsettled_and_passes_errors_on() {
        let mut n = 0usize;
        let s = run_to_steady(
            &mut n,
            25,
            10,
            |n, _| {
                *n += 1;
                Ok(())
            },
            |n| Ok(*n as f64),
            |_, _| false,
        )
        .unwrap();
        assert!(!s.settled);
        assert_eq!((s.steps, s.value, s.previous), (25, 20.0, 20.0));
        let e = run_to_steady(
            &mut n,
            5,
            1,
            |_, _| anyhow::bail!("boom"),
            |_| Ok(0.0),
            |_, _| true,
        );
        assert!(e.is_err());
    }
}
