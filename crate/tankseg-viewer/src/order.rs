//! The order points are uploaded in: shuffled, so that any prefix is an even sample of the cloud
//! (the view draws a prefix while the camera moves).

/// 0..n in a fixed pseudo-random order (Fisher–Yates with a 64-bit xorshift).
pub fn shuffled(n: usize) -> Vec<u32> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for i in (1..n).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let j = (state % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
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
