//! Small tools over frame-rate signals that the tempo, beat and onset stages share: the moving
//! maximum, and a peak's sub-frame position from a parabola through its neighbours.
//!
//! Touch this when another stage needs the same. It uses nothing else of the recording stage.

/// The maximum of `values` over `i − half ..= i + half`, for every `i` (monotonic deque).
pub(crate) fn moving_max(values: &[f32], half: usize) -> Vec<f32> {
    let n = values.len();
    let mut out = vec![0.0; n];
    let mut deque = std::collections::VecDeque::with_capacity(2 * half + 2);
    let mut next = 0;
    for (i, slot) in out.iter_mut().enumerate() {
        let hi = (i + half + 1).min(n);
        while next < hi {
            while deque
                .back()
                .is_some_and(|&j: &usize| values[j] <= values[next])
            {
                deque.pop_back();
            }
            deque.push_back(next);
            next += 1;
        }
        while deque.front().is_some_and(|&j| j + half < i) {
            deque.pop_front();
        }
        *slot = deque.front().map_or(0.0, |&j| values[j]);
    }
    out
}

/// The sub-frame offset of the peak at `i` by a parabola through its neighbours, in frames.
pub(crate) fn refine(values: &[f32], i: usize) -> f64 {
    if i == 0 || i + 1 >= values.len() {
        return 0.0;
    }
    let (a, b, c) = (
        f64::from(values[i - 1]),
        f64::from(values[i]),
        f64::from(values[i + 1]),
    );
    let denom = a - 2.0 * b + c;
    if denom >= 0.0 || !denom.is_finite() {
        return 0.0;
    }
    (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
}

/// [`refine`] for `f64` values.
pub(crate) fn refine_f64(values: &[f64], i: usize) -> f64 {
    if i == 0 || i + 1 >= values.len() {
        return 0.0;
    }
    let (a, b, c) = (values[i - 1], values[i], values[i + 1]);
    let denom = a - 2.0 * b + c;
    if denom >= 0.0 || !denom.is_finite() {
        return 0.0;
    }
    (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
}
