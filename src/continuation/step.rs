//! Step-size control: grow after easy corrections, shrink after hard ones, halve after a
//! failed one, and give up below the minimum.

/// The step size of a branch, in the scaled pseudo-arclength of [`super::predictor::Metric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepControl {
    /// The step the next predictor takes.
    pub step: f64,
    /// No step is larger.
    pub max_step: f64,
    /// A step halved below this ends the branch.
    pub min_step: f64,
}

/// The predictor residual a comfortable step leaves (`max |F|` of the scaled rows).
pub const NOMINAL_RESIDUAL: f64 = 1e-3;
/// The first contraction of the corrector a comfortable step leaves.
pub const NOMINAL_CONTRACTION: f64 = 0.2;
/// The most a step grows or shrinks at once.
const MAX_FACTOR: f64 = 2.0;

impl StepControl {
    /// A control starting at `step`, kept within `[min_step, max_step]`.
    pub fn new(step: f64, min_step: f64, max_step: f64) -> Self {
        Self {
            step: step.clamp(min_step, max_step),
            max_step,
            min_step,
        }
    }

    /// The factor for the next step after a corrector whose residuals were `history` (at the
    /// predictor first). A tangent predictor misses the branch by `O(h^2)` and the chord
    /// corrector contracts by `O(h)`, so the step that would leave the nominal values is
    /// `h sqrt(NOMINAL_RESIDUAL / r_0)` and `h NOMINAL_CONTRACTION / (r_1 / r_0)`; the
    /// smaller of the two, within a factor of two either way.
    pub fn factor(history: &[f64]) -> f64 {
        let Some(&r0) = history.first() else {
            return 1.0;
        };
        let by_residual = (NOMINAL_RESIDUAL / r0).sqrt();
        let by_contraction = match history.get(1) {
            Some(&r1) if r0 > 0.0 => NOMINAL_CONTRACTION / (r1 / r0),
            // The predictor itself met the tolerance.
            _ => MAX_FACTOR,
        };
        let f = by_residual.min(by_contraction);
        if f.is_nan() {
            1.0
        } else {
            f.clamp(1.0 / MAX_FACTOR, MAX_FACTOR)
        }
    }

    /// After a step accepted with corrector residuals `history`.
    pub fn accepted(&mut self, history: &[f64]) {
        self.step = (self.step * Self::factor(history)).clamp(self.min_step, self.max_step);
    }

    /// After a failed step: halves it; `false` once it would fall below the minimum.
    pub fn failed(&mut self) -> bool {
        self.step *= 0.5;
        self.step >= self.min_step
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_follow_the_corrector_within_bounds() {
        // An easy step (small predictor residual, fast contraction): doubled, up to the cap.
        let mut c = StepControl::new(0.01, 1e-4, 0.03);
        c.accepted(&[1e-5, 1e-7, 1e-9]);
        assert_eq!(c.step, 0.02);
        c.accepted(&[1e-5, 1e-7]);
        assert_eq!(c.step, 0.03, "capped at the maximum");
        // The nominal step: kept.
        let mut c = StepControl::new(0.01, 1e-4, 0.03);
        c.accepted(&[NOMINAL_RESIDUAL, NOMINAL_RESIDUAL * NOMINAL_CONTRACTION]);
        assert!((c.step - 0.01).abs() < 1e-15);
        // Four times the nominal residual: the h^2 law halves the step.
        c.accepted(&[4.0 * NOMINAL_RESIDUAL, 1e-8]);
        assert!((c.step - 0.005).abs() < 1e-15);
        // A slow contraction shrinks it in proportion, at most by half.
        c.accepted(&[1e-6, 0.8e-6]);
        assert!((c.step - 0.0025).abs() < 1e-15);
        // A predictor on the branch already: grow.
        c.accepted(&[1e-12]);
        assert!((c.step - 0.005).abs() < 1e-15);
        let mut halvings = 0;
        while c.failed() {
            halvings += 1;
        }
        // 0.005 / 2^k >= 1e-4 for k <= 5; the sixth halving ends the branch.
        assert_eq!(halvings, 5);
        assert!(c.step < c.min_step);
        // A start outside the bounds is brought inside them.
        assert_eq!(StepControl::new(1.0, 1e-4, 0.02).step, 0.02);
        assert_eq!(StepControl::new(0.0, 1e-4, 0.02).step, 1e-4);
    }
}
