//! A small deterministic generator for tests and benchmarks: Knuth's MMIX linear
//! congruential generator (multiplier 6364136223846793005, increment
//! 1442695040888963407), the top 53 bits as a uniform number in [0, 1). No test depends on
//! a seed it cannot reproduce, and no dependency is needed for a handful of draws.

/// The generator's state.
#[derive(Debug, Clone)]
pub struct Lcg(pub u64);

impl Lcg {
    /// The next number, uniform in [0, 1).
    #[allow(clippy::should_implement_trait)] // not an iterator: it never ends
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The next number, uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}
