//! The order points are uploaded in: shuffled, so that any prefix is an even sample of the cloud
//! (the view draws a prefix while the camera moves).

/// Fisher–Yates with a 64-bit xorshift from a fixed seed: the same order on every run.
pub struct Shuffler(u64);

impl Default for Shuffler {
    fn default() -> Shuffler {
        Shuffler(0x9E37_79B9_7F4A_7C15)
    }
}

impl Shuffler {
    pub fn shuffle(&mut self, v: &mut [u32]) {
        for i in (1..v.len()).rev() {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            // The high bits scaled to 0..=i (Lemire), not a 64-bit division per point: with the
            // reciprocal in `Lod::new`, 10 M points' level of detail took 167 ms instead of 306.
            let j = (((self.0 >> 32) * (i as u64 + 1)) >> 32) as usize;
            v.swap(i, j);
        }
    }
}

/// 0..n in a fixed pseudo-random order.
pub fn shuffled(n: usize) -> Vec<u32> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    Shuffler::default().shuffle(&mut order);
    order
}

#[cfg(test)]
mod tests {
    #[test]
    fn shuffle_is_a_permutation() {
        let mut o = super::shuffled(1000);
        assert_ne!(o[..10], (0..10).collect::<Vec<u32>>()[..]);
        o.sort();
        assert_eq!(o, (0..1000).collect::<Vec<u32>>());
    }
}
