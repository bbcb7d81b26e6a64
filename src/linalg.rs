//! The small vector kernels every layer shares, one of each: aᵀb, y ← a·x + y, and a
//! reproducible pseudo-random sequence (xorshift64) for start designs, perturbations and
//! eigensolver start vectors: the same numbers on every machine and thread count.

/// aᵀb, summed in index order (the order every result of linkopt was computed in).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// y ← a·x + y.
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// xorshift64.
pub(crate) struct XorShift(u64);

impl XorShift {
    /// Seeded through a multiplicative hash (never zero).
    pub fn new(seed: u64) -> Self {
        XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// Starting from this state as it is (non-zero).
    pub fn from_state(state: u64) -> Self {
        XorShift(state)
    }

    /// A uniform number in [0, 1).
    pub fn unit(&mut self) -> f64 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform number in [−½, ½).
    pub fn centred(&mut self) -> f64 {
        self.unit() - 0.5
    }
}
