//! SplitMix64 (Steele, Lea and Flood, 2014): the small deterministic stream
//! of words the integration tests draw their inputs from, one copy for all.
//! Include with `#[path = "support/splitmix.rs"] mod splitmix;`.
#![allow(dead_code)]

/// The generator, from its state (the seed).
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next word of the stream.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`, from the top 53 bits of the next word.
    pub fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}
